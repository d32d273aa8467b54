"""Issue 18: labelling respects geometry first, no valid frame with a swapped rod, gates from the
sensor models, reasons that point at the cause."""
import math
from dataclasses import replace

import numpy as np
import pytest
from tensegrity_base.camera.model import default_overhead_camera
from tensegrity_base.pose.assign import label_caps
from tensegrity_base.pose.config import TrackerConfig
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.pose.geometry import default_geometry
from tensegrity_base.pose.register import CapFit
from tensegrity_base.render.dataset import random_endcaps, strain_from_endcaps
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose

SWAP = [1, 0, 2, 3, 4, 5]  # rod 0's two ends exchanged


def _fits(caps, conf=0.9):
    return [[CapFit(caps[a], 0.002, 60, conf), CapFit(caps[b], 0.002, 60, conf)]
            for a, b in default_geometry().rod_caps]


def test_motion_prior_cannot_choose_a_labelling_that_does_not_fit_the_tendons():
    g = default_geometry()
    caps = endcaps_at_pose(0.1, -0.2, 0.7, (0, 2, 5))
    # The last estimate says rod 0 is the other way round: that labelling breaks the tendon
    # topology, so the prior must not pick it (the bug of issue 18: 149 of 200 frames swapped).
    lab = label_caps(_fits(caps), g, previous=caps[SWAP])
    got = np.array([f.centre for f in lab.fits])
    assert np.allclose(got, caps) and not lab.ambiguous
    # With strain lengths the same holds, and the swapped labelling does not fit at all.
    strain = g.tendon_lengths(caps)
    lab = label_caps(_fits(caps), g, strain, 0.005, previous=caps[SWAP])
    assert np.allclose(np.array([f.centre for f in lab.fits]), caps)
    assert label_caps(_fits(caps[SWAP]), g, strain, 0.005) is not None  # blobs are unlabelled: still solvable


def test_unrelated_frames_stamped_at_30hz_never_give_a_swapped_rod(camera):
    # The reproduction: independent random poses with made-up 1/30 s stamps, tracked.
    rng = np.random.default_rng(7)
    tracker = PoseEstimator(camera)
    valid = 0
    for k in range(12):
        caps = random_endcaps(rng, camera)
        rgb, depth = render_frame(camera, caps, rng=rng)
        est = tracker.estimate(rgb, depth, frame=k, timestamp_s=k / 30.0)
        if est.valid:
            valid += 1
            assert np.max(np.linalg.norm(est.endcaps_m - caps, axis=1)) < 0.03
    assert valid >= 8


def test_strain_gate_is_three_sigma_of_the_calibration_residual(camera, rng):
    cfg = TrackerConfig(strain_residual_mm=2.0)
    assert cfg.strain_gate_m == pytest.approx(0.006)
    caps = endcaps_at_pose(0.0, 0.1, 0.4, (0, 2, 5))
    rgb, depth = render_frame(camera, caps, rng=rng)
    good = strain_from_endcaps(caps, rng, 2.0)
    assert PoseEstimator(camera, cfg).estimate(rgb, depth, good).valid
    # Lengths off by 12 mm in a pattern the caps cannot follow: beyond 3 sigma of a 2 mm sensor.
    bad = good + 12.0 * np.array([1, -1, 1, -1, 1, -1, 1, -1, 1])
    est = PoseEstimator(camera, cfg).estimate(rgb, depth, bad)
    assert not est.valid and "strain" in est.reason
    # A sensor calibrated to 5 mm accepts more (gate 15 mm), as its residual says it should.
    assert TrackerConfig(strain_residual_mm=5.0).strain_gate_m == pytest.approx(0.015)


def test_a_faint_cap_cannot_make_a_frame_valid_without_strain():
    g = default_geometry()
    camera = default_overhead_camera((0.0, 0.0), height_m=2.4, tilt_rad=0.1)
    est = PoseEstimator(camera)
    caps = endcaps_at_pose(0.0, 0.0, 0.3, (0, 2, 5))
    fits = tuple(CapFit(caps[i], 0.002, 60, 0.05 if i == 3 else 0.9) for i in range(6))
    conf = np.array([f.confidence for f in fits])
    reason = est._unseen_reason(fits, None, conf)
    assert "cap 3 (green) seen only faintly" in reason and "colour" in reason
    assert est._placeable(tuple(None if c < est.config.low_confidence else f for f, c in zip(fits, conf, strict=True)), None)
    # With strain lengths the rods and tendons pin it: placeable.
    strain = g.tendon_lengths(caps)
    assert not est._placeable(tuple(None if c < 0.2 else f for f, c in zip(fits, conf, strict=True)), strain)


def test_motion_blurred_frame_is_valid_and_close_or_invalid(camera):
    rng = np.random.default_rng(3)
    noise = replace(NoiseModel(), motion_blur_px=14.0)
    for _ in range(4):
        caps = random_endcaps(rng, camera)
        rgb, depth = render_frame(camera, caps, noise=noise, rng=rng)
        est = PoseEstimator(camera).estimate(rgb, depth)
        if est.valid:
            assert np.max(np.linalg.norm(est.endcaps_m - caps, axis=1)) < 0.03
        else:
            assert est.reason


def test_a_wrong_camera_height_is_named_as_the_cause(camera, rng):
    caps = endcaps_at_pose(0.0, 0.0, 0.0, (0, 2, 5))
    rgb, depth = render_frame(camera, caps, rng=rng)
    T = np.array(camera.T_world_camera)
    T[2, 3] += 0.2  # camera.json says 2.6 m, the camera hangs at 2.4 m
    est = PoseEstimator(camera.with_extrinsic(T)).estimate(rgb, depth)
    assert not est.valid and "camera pose is wrong" in est.reason and "calibrate-camera" in est.reason


def test_red_squares_on_the_floor_are_not_caps(camera, rng):
    from tensegrity_base.render.scene import FloorDecal, Scene

    caps = endcaps_at_pose(0.2, 0.0, 1.0, (1, 2, 4))
    red = np.broadcast_to(np.array([205, 22, 38], np.uint8), (8, 8, 3)).copy()
    # Red paper right next to the robot, at the rod length from a red cap.
    scene = Scene(decals=[FloorDecal(red, (float(caps[0, 0]) + 0.1, float(caps[0, 1]) - 0.27), 0.04),
                          FloorDecal(red, (-0.4, 0.3), 0.06)])
    rgb, depth = render_frame(camera, caps, rng=rng, scene=scene)
    est = PoseEstimator(camera).estimate(rgb, depth)
    assert est.valid, est.reason
    assert np.max(np.linalg.norm(est.endcaps_m - caps, axis=1)) < 0.02


def test_timestamps_none_means_independent_frames(camera, rng):
    tracker = PoseEstimator(camera)
    caps = endcaps_at_pose(0.0, 0.0, 0.0, (0, 2, 5))
    rgb, depth = render_frame(camera, caps, rng=rng)
    assert tracker.estimate(rgb, depth, frame=0).valid
    assert tracker.tracking  # the estimate is kept, but only a stamped next frame may use it
    prior = tracker._last.copy()
    tracker.estimate(rgb, depth, frame=1)
    assert np.allclose(math.hypot(*(tracker._last - prior)[0, :2]), 0.0, atol=0.01)
