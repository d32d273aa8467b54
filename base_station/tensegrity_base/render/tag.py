"""Printed tag36h11 AprilTags as floor decals, drawn with OpenCV's AprilTag dictionary."""
from __future__ import annotations

import cv2
import numpy as np

from tensegrity_base.render.scene import FloorDecal

BITS_BLACK = 8  # black border + 6 x 6 data bits: the tag "size" is this square's side
BITS_TOTAL = 10  # plus one white bit of quiet zone on each side


def tag_image(tag_id: int, px_per_bit: int = 24) -> np.ndarray:
    """(N, N) uint8 picture of a tag36h11 tag with its white quiet zone; row 0 = the tag's top."""
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    inner = cv2.aruco.generateImageMarker(dictionary, int(tag_id), BITS_BLACK * px_per_bit, borderBits=1)
    return cv2.copyMakeBorder(inner, px_per_bit, px_per_bit, px_per_bit, px_per_bit, cv2.BORDER_CONSTANT, value=255)


def tag_decal(tag_id: int, size_m: float, center_xy: tuple[float, float] = (0.0, 0.0),
              yaw_rad: float = 0.0) -> FloorDecal:
    """A tag whose black square has side `size_m`, lying on the floor (see FloorDecal for yaw)."""
    return FloorDecal(tag_image(tag_id), center_xy, size_m * BITS_TOTAL / BITS_BLACK, yaw_rad)
