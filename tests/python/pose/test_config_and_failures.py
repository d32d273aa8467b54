"""Tracker settings files, optimiser failures turned into invalid frames, the synthetic source."""
import json

import numpy as np
import pytest
import tensegrity_base.pose.joint as joint
from tensegrity_base.camera.sources import SyntheticSource
from tensegrity_base.errors import InputError
from tensegrity_base.pose.config import load_tracker_config
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose


def test_config_file_overrides_and_refusals(tmp_path):
    good = tmp_path / "tracker.yaml"
    good.write_text("version: 1\nmin_blob_px: 9\nhsv:\n  green: [[70, 90, 30], [99, 255, 255]]\n")
    cfg = load_tracker_config(good)
    assert cfg.min_blob_px == 9 and cfg.hsv["green"] == ((70, 90, 30), (99, 255, 255))
    assert cfg.hsv["red"][0][0] > cfg.hsv["red"][1][0]  # untouched default still wraps
    cases = [({"version": 2}, "field 'version' must be 1"), ({"version": 1, "colour_gain": 2}, "unknown field 'colour_gain'"),
             ({"version": 1, "hsv": {"pink": [[0, 0, 0], [1, 1, 1]]}}, "'hsv.pink' is not one of"),
             ({"version": 1, "hsv": {"red": [1, 2]}}, r"'hsv.red' must be \[\[h, s, v\], \[h, s, v\]\]")]
    for doc, message in cases:
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps(doc))
        with pytest.raises(InputError, match=message):
            load_tracker_config(bad)
    with pytest.raises(InputError, match="not found"):
        load_tracker_config(tmp_path / "missing.json")


def test_optimiser_failure_gives_an_invalid_frame_with_the_reason(camera, rng, monkeypatch):
    caps = endcaps_at_pose(0.0, 0.0, 0.2)
    rgb, depth = render_frame(camera, caps, rng=rng)

    class Failed:
        status, message, x = 0, "the maximum number of function evaluations is exceeded", np.zeros(18)

    monkeypatch.setattr(joint, "least_squares", lambda *a, **k: Failed())
    est = PoseEstimator(camera).estimate(rgb, depth)
    assert not est.valid and est.reason.startswith("optimiser failed: the maximum number")
    assert est.endcaps_m is None

    def raising(*a, **k):
        raise ValueError("Residuals are not finite in the initial point.")

    monkeypatch.setattr(joint, "least_squares", raising)
    est = PoseEstimator(camera).estimate(rgb, depth)
    assert not est.valid and "not finite" in est.reason


def test_synthetic_source_feeds_the_estimator(camera):
    path = [endcaps_at_pose(-0.2 + 0.1 * k, 0.0, 0.1 * k) for k in range(3)]
    with SyntheticSource(camera, lambda i: (path[i], None, i / 10.0), count=3) as source:
        frames = list(source.frames())
    assert [f.timestamp_s for f in frames] == [0.0, 0.1, 0.2]
    tracker = PoseEstimator(camera)
    for frame, caps in zip(frames, path, strict=True):
        est = tracker.estimate(frame.rgb, frame.depth, frame.strain_mm, frame.index, frame.timestamp_s)
        assert est.valid and np.median(np.linalg.norm(est.endcaps_m - caps, axis=1)) < 0.01


def test_joint_jacobian_matches_finite_differences():
    from scipy.optimize import approx_fprime
    from tensegrity_base.pose.config import TrackerConfig
    from tensegrity_base.pose.geometry import default_geometry
    from tensegrity_base.pose.register import CapFit

    g = default_geometry()
    caps = endcaps_at_pose(0.2, 0.1, 0.4)
    r = np.random.default_rng(3)
    fits = tuple(None if i == 2 else CapFit(caps[i] + r.normal(0, 0.003, 3), 0.002, 50, 0.7) for i in range(6))
    problem = joint.JointProblem(fits, g.tendon_lengths(caps) + 0.004, g, TrackerConfig())
    x = (caps + r.normal(0, 0.01, (6, 3))).ravel()
    x[2 * 3 + 2] = 0.0  # one cap below the floor: the one-sided floor term is active
    numeric = np.array([approx_fprime(x, lambda v, k=k: problem.residuals(v)[k], 1e-7)
                        for k in range(len(problem.residuals(x)))])
    assert np.allclose(problem.jacobian(x), numeric, rtol=1e-4, atol=1e-2)


@pytest.mark.parametrize("key,value,message", [
    ("min_blob_px", "four", "field 'min_blob_px' must be a whole number, got 'four'"),
    ("min_blob_px", 2.5, "field 'min_blob_px' must be a whole number"),
    ("strain_residual_mm", -1, "field 'strain_residual_mm' is -1, outside"),
    ("low_confidence", True, "field 'low_confidence' must be a number"),
    ("tendon_range_m", [0.3, 0.1], "field 'tendon_range_m' must be"),
    ("hsv", {"green": [[70, 90, 30], [99, 300, 255]]}, "'hsv.green': s must be a whole number 0..255, got 300"),
    ("hsv", "green", "field 'hsv' must map colour names"),
    ("max_strain_rms_m", 0.02, "field 'max_strain_rms_m' is gone: the strain gate is now"),
])
def test_bad_values_are_refused_with_the_key_named(tmp_path, key, value, message):
    bad = tmp_path / "tracker.json"
    bad.write_text(json.dumps({"version": 1, key: value}))
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("(", r"\(")):
        load_tracker_config(bad)


def test_a_corrupt_first_frame_is_reported_like_any_other(tmp_path, camera):
    import subprocess
    import sys

    import cv2
    from tensegrity_base.render.dataset import write_synthetic_folder

    folder = tmp_path / "frames"
    write_synthetic_folder(folder, camera, [endcaps_at_pose(0, 0, 0.4 * k) for k in range(3)],
                           rng=np.random.default_rng(1))
    (folder / "color" / "000000.png").write_bytes(b"not a png")
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "pose", str(folder), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    docs = [json.loads(line) for line in r.stdout.splitlines()]
    assert [d["valid"] for d in docs] == [False, True, True]
    assert "000000.png" in docs[0]["reason"]
    assert all(d["timestamp_s"] is None for d in docs[1:])  # no stamps in the folder: independent frames
    assert cv2.imread(str(folder / "color" / "000001.png")) is not None


def test_strain_residual_comes_from_the_recorded_calibration(tmp_path):
    from tensegrity_base.pose.config import strain_residual_from_calibration

    robot = tmp_path / "robot.json"
    robot.write_text(json.dumps({"version": 1, "strain_calibration": {"m": [0.04] * 9, "b": [14.0] * 9, "fits": {
        "0": {"r2": 0.999, "max_residual_mm": 1.2, "points": 5}, "4": {"r2": 0.998, "max_residual_mm": 3.4}}}}))
    assert strain_residual_from_calibration(robot) == pytest.approx(3.4)
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps({"m": [0.04] * 9, "b": [14.0] * 9}))
    with pytest.raises(InputError, match="no 'strain_calibration.fits'"):
        strain_residual_from_calibration(bare)
    robot.write_text(json.dumps({"strain_calibration": {"fits": {"2": {"max_residual_mm": "big"}}}}))
    with pytest.raises(InputError, match="fits.2.max_residual_mm' must be a number"):
        strain_residual_from_calibration(robot)
