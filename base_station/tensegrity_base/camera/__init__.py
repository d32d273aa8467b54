"""Camera sources (RealSense, replay, synthetic), frames folders, camera.json and calibration."""
