"""HSV segmentation, red across hue 0 (the published tracker's red range missed it)."""
import numpy as np
from tensegrity_base.pose.config import TrackerConfig, default_hsv_ranges
from tensegrity_base.pose.geometry import robot_reference
from tensegrity_base.pose.segment import find_candidates, hsv_mask
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose
from tensegrity_base.render.scene import CAP_ALBEDO_RGB


def _hsv_pixels(hues):
    hsv = np.array([[[h, 200, 180] for h in hues]], np.uint8)
    return hsv


def test_wrapping_red_range_takes_both_sides_of_hue_zero():
    red = default_hsv_ranges()["red"]
    assert red[0][0] > red[1][0]  # low hue above high hue: wraps
    mask = hsv_mask(_hsv_pixels([175, 179, 0, 3, 9, 12, 90, 150]), red)[0] > 0
    assert mask.tolist() == [True, True, True, True, True, False, False, False]


def test_non_wrapping_range_is_an_ordinary_interval():
    green = default_hsv_ranges()["green"]
    mask = hsv_mask(_hsv_pixels([74, 75, 85, 95, 96, 0]), green)[0] > 0
    assert mask.tolist() == [False, True, True, True, False, False]


def test_red_cap_with_hue_just_above_zero_is_found(camera):
    # Paint rod 0 a red of hue about 2 (OpenCV units): the published range [160, 180] sees
    # almost none of it, ours finds both caps with full blobs.
    caps = endcaps_at_pose(0.0, 0.1, 0.4, (0, 2, 5))
    colours = dict(CAP_ALBEDO_RGB, red=(205, 30, 18))
    rgb, depth = render_frame(camera, caps, noise=NoiseModel(), rng=np.random.default_rng(3), cap_rgb=colours)
    ours = TrackerConfig()
    ref = robot_reference()["camera"]["hsv_ranges_opencv"]["red"]
    published = TrackerConfig(hsv=dict(ours.hsv, red=(tuple(ref[0]), tuple(ref[1]))))
    found = find_candidates(rgb, depth, camera, ours)["red"]
    missed = find_candidates(rgb, depth, camera, published)["red"]
    assert len(found) == 2
    ours_px = sum(c.pixels for c in found)
    published_px = sum(c.pixels for c in missed)
    assert published_px < 0.25 * ours_px
    # Every found red blob lies on a red cap.
    for cand in found:
        assert min(np.linalg.norm(caps[:2] - cand.centroid, axis=1)) < 0.02


def test_blob_points_drop_the_floor_seen_at_a_caps_rim(camera):
    # Blur spreads a raised cap's colour onto floor pixels around it; their depth (about 0.2 m
    # further) must not end up among the cap's points.
    caps = endcaps_at_pose(0.0, 0.0, 0.0, (0, 2, 5))
    top = int(np.argmax(caps[:, 2]))
    assert caps[top, 2] > 0.15
    rgb, depth = render_frame(camera, caps, noise=NoiseModel(blur_sigma_px=1.2), rng=np.random.default_rng(0))
    colour = ("red", "green", "blue")[top // 2]
    cands = find_candidates(rgb, depth, camera, TrackerConfig())[colour]
    mine = [c for c in cands if np.linalg.norm(c.centroid - caps[top]) < 0.04]
    assert len(mine) == 1
    z = mine[0].points[:, 2]
    assert z.min() > caps[top, 2] - 0.03


def test_widened_ranges_wrap_across_hue_0_and_keep_grey_out():
    from tensegrity_base.pose.segment import widened

    assert widened(((75, 100, 30), (95, 255, 255)), 8, 40, 40) == ((67, 60, 25), (103, 255, 255))
    lo, hi = widened(((2, 100, 30), (12, 255, 255)), 8, 40, 40)  # now wraps: 174 .. 20
    assert (lo[0], hi[0]) == (174, 20)
    lo, hi = widened(((170, 90, 30), (5, 255, 255)), 8, 80, 40)  # already wrapping
    assert (lo[0], hi[0]) == (162, 13) and lo[1] == 45  # saturation floor never below 45
    assert widened(((0, 100, 30), (175, 255, 255)), 8, 0, 0) == ((0, 100, 30), (175, 255, 255))  # all hues
