"""Issue 18: colours calibrated from the robot itself; a robot painted unlike ours is tracked."""
import colorsys
import json
import subprocess
import sys

import numpy as np
import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.pose.colour_cal import calibrate_colours, hue_diff
from tensegrity_base.pose.config import TrackerConfig, load_tracker_config
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.pose.geometry import default_geometry
from tensegrity_base.render.dataset import random_endcaps, write_synthetic_folder
from tensegrity_base.render.renderer import render_frame, render_frame_visibility


def _paint(hues_opencv, value=0.82):
    """Cap albedos at the given OpenCV hues (0..180)."""
    out = {}
    for name, h in hues_opencv.items():
        r, g, b = colorsys.hsv_to_rgb((h % 180) / 180.0, 0.85, value)
        out[name] = (round(255 * r), round(255 * g), round(255 * b))
    return out


# The lab robot: green at hue 67, blue at 114, red at hue 0, brightness up to 210.
LAB = _paint({"red": 0, "green": 67, "blue": 114})


def _frames(camera, rng, paint, n, fully_visible=False):
    """n rendered frames of random poses; fully_visible: only poses where every cap shows at least
    half of itself (the robot's motor housings often cover one)."""
    out = []
    while len(out) < n:
        caps = random_endcaps(rng, camera)
        rgb, depth, visible = render_frame_visibility(camera, caps, rng=rng, cap_rgb=paint)
        if not fully_visible or np.all(visible >= 0.5):
            out.append((rgb, depth, caps))
    return out


def _images(frames):
    return [(rgb, depth) for rgb, depth, _ in frames]


def test_shipped_defaults_miss_the_lab_robot_and_calibration_finds_it(camera):
    rng = np.random.default_rng(11)
    frames = _frames(camera, rng, LAB, 5)
    result = calibrate_colours(_images(frames), camera, default_geometry())
    (r_lo, _, _), (r_hi, _, _) = result.hsv["red"][0], result.hsv["red"][1]
    assert r_lo > r_hi  # red wraps across hue 0
    for name, hue in (("red", 0), ("green", 67), ("blue", 114)):
        assert abs(hue_diff(result.mean_hue[name], hue)) < 6
    cfg = TrackerConfig(hsv=result.hsv)
    test = _frames(camera, rng, LAB, 4, fully_visible=True)
    for rgb, depth, caps in test:
        est = PoseEstimator(camera, cfg).estimate(rgb, depth)
        assert est.valid, est.reason
        assert np.median(np.linalg.norm(est.endcaps_m - caps, axis=1)) < 0.005
    # The published ranges alone see nothing (the finding); re-detection widens them
    # within limits, and whatever it then reports valid is right.
    fixed = TrackerConfig(widen_hue=0, widen_sat=0, widen_val=0)
    assert not PoseEstimator(camera, fixed).estimate(*test[0][:2]).valid
    for rgb, depth, caps in test:
        est = PoseEstimator(camera).estimate(rgb, depth)
        assert not est.valid or np.max(np.linalg.norm(est.endcaps_m - caps, axis=1)) < 0.03


@pytest.mark.parametrize("hues", [{"red": 170, "green": 40, "blue": 100}, {"red": 8, "green": 75, "blue": 130}])
def test_any_three_well_separated_hues(camera, hues):
    rng = np.random.default_rng(2)
    paint = _paint(hues)
    result = calibrate_colours(_images(_frames(camera, rng, paint, 5)), camera, default_geometry())
    for name, hue in hues.items():
        assert abs(hue_diff(result.mean_hue[name], hue)) < 6, (name, result.mean_hue)
    rgb, depth, _ = _frames(camera, rng, paint, 1, fully_visible=True)[0]
    assert PoseEstimator(camera, TrackerConfig(hsv=result.hsv)).estimate(rgb, depth).valid


def test_frames_without_the_robot_are_refused_with_a_plain_reason(camera):
    rng = np.random.default_rng(0)
    empty = [render_frame(camera, None, rng=rng) for _ in range(2)]
    with pytest.raises(InputError, match="no frame of 2 shows six caps"):
        calibrate_colours(empty, camera, default_geometry())


def test_redetection_widens_a_range_that_drifted(camera):
    # Ranges calibrated under other light: the green one now sits 7 hue units off the caps.
    rng = np.random.default_rng(4)
    result = calibrate_colours(_images(_frames(camera, rng, LAB, 5)), camera, default_geometry())
    (lo, hi) = result.hsv["green"]
    mean = result.mean_hue["green"]
    narrow = ((int(mean) + 7, lo[1], lo[2]), (int(mean) + 14, hi[1], hi[2]))
    hsv = dict(result.hsv, green=narrow)
    rgb, depth, _ = _frames(camera, rng, LAB, 1, fully_visible=True)[0]
    assert not PoseEstimator(camera, TrackerConfig(hsv=hsv, widen_hue=0, widen_sat=0, widen_val=0)).estimate(
        rgb, depth).valid
    est = PoseEstimator(camera, TrackerConfig(hsv=hsv)).estimate(rgb, depth)
    assert est.valid, est.reason


def test_cli_writes_a_tracker_file_that_pose_uses(tmp_path, camera):
    rng = np.random.default_rng(9)
    folder = tmp_path / "frames"
    write_synthetic_folder(folder, camera, [random_endcaps(rng, camera) for _ in range(4)], rng=rng, cap_rgb=LAB)
    out = tmp_path / "tracker.json"
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "calibrate-colours", str(folder), "--out",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "wraps across hue 0" in r.stdout
    cfg = load_tracker_config(out)
    assert json.loads(out.read_text())["version"] == 1
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "pose", str(folder), "--json", "--config",
                        str(out)], capture_output=True, text=True, timeout=120)
    docs = [json.loads(line) for line in r.stdout.splitlines()]
    assert sum(d["valid"] for d in docs) >= 3, [d["reason"] for d in docs]
    assert cfg.hsv["green"] != TrackerConfig().hsv["green"]
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "calibrate-colours", str(tmp_path / "nope")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "not found" in r.stderr and "Traceback" not in r.stderr
