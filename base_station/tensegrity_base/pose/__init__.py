"""Pose estimation from overhead RGB-D frames: segmentation, registration, joint optimisation."""
