"""Synthetic RGB-D renderer of the robot (numpy + OpenCV), used by the tests and the SIL camera."""
