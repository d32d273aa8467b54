"""Known-answer poses on rendered frames, occlusion, lost-and-found and honest invalid frames."""
import math

import numpy as np
import pytest
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.pose.se2 import ground_face, heading_error, pose_from_endcaps
from tensegrity_base.render.dataset import random_endcaps, strain_from_endcaps
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose
from tensegrity_base.render.scene import Obstacle

# The accuracy goal (the published tracker's claim against motion capture).
CAP_TOL_M, HEADING_TOL_DEG = 0.01, 3.0


def _check(est, caps, cap_tol=CAP_TOL_M):
    assert est.valid, est.reason
    err = np.linalg.norm(est.endcaps_m - caps, axis=1)
    assert np.median(err) < cap_tol, err
    assert math.degrees(heading_error(est.pose[2], pose_from_endcaps(caps)[2])) < HEADING_TOL_DEG
    assert np.hypot(*(np.subtract(est.pose[:2], pose_from_endcaps(caps)[:2]))) < cap_tol


@pytest.mark.parametrize("x,y,heading,face", [
    (0.0, 0.0, 0.0, (0, 2, 5)), (0.4, -0.2, 2.0, (1, 2, 4)), (-0.5, 0.3, -1.2, (0, 3, 4)),
    (0.2, 0.35, 3.0, (1, 2, 5)), (-0.3, -0.3, 0.7, (1, 3, 4)), (0.6, 0.1, -2.6, (0, 3, 5)),
])
def test_known_pose_on_every_ground_face(camera, rng, x, y, heading, face):
    caps = endcaps_at_pose(x, y, heading, face)
    rgb, depth = render_frame(camera, caps, noise=NoiseModel(), rng=rng)
    est = PoseEstimator(camera).estimate(rgb, depth)
    _check(est, caps)
    assert est.ground_face == face == ground_face(caps)
    assert np.all(est.confidence > 0)


def test_strain_lengths_are_used_and_keep_accuracy(camera, rng):
    caps = random_endcaps(rng, camera)
    rgb, depth = render_frame(camera, caps, rng=rng)
    est = PoseEstimator(camera).estimate(rgb, depth, strain_from_endcaps(caps, rng))
    _check(est, caps)


def test_frame_without_robot_is_invalid_not_a_guess(camera, rng):
    rgb, depth = render_frame(camera, None, obstacles=[Obstacle("box", (0.3, 0.2))], rng=rng)
    est = PoseEstimator(camera).estimate(rgb, depth)
    assert not est.valid and "not seen" in est.reason
    assert est.endcaps_m is None and est.pose is None and est.ground_face is None
    assert est.to_json_dict()["pose"] is None


def test_all_zero_depth_is_invalid_with_its_reason(camera, rng):
    caps = endcaps_at_pose(0, 0, 0)
    rgb, depth = render_frame(camera, caps, rng=rng)
    est = PoseEstimator(camera).estimate(rgb, np.zeros_like(depth))
    assert not est.valid and "all zero" in est.reason


def test_hidden_cap_with_strain_is_placed_within_2cm(camera, rng):
    caps = endcaps_at_pose(0.1, -0.1, 1.0, (0, 2, 5))
    rgb, depth = render_frame(camera, caps, rng=rng, hidden_caps=(3,))
    est = PoseEstimator(camera).estimate(rgb, depth, strain_from_endcaps(caps, rng))
    assert est.valid, est.reason
    assert est.confidence[3] == 0.0
    assert np.linalg.norm(est.endcaps_m[3] - caps[3]) < 0.02
    _check(est, caps, cap_tol=0.02)


def test_hidden_cap_without_strain_is_an_honest_invalid(camera, rng):
    caps = endcaps_at_pose(0.1, -0.1, 1.0, (0, 2, 5))
    rgb, depth = render_frame(camera, caps, rng=rng, hidden_caps=(3,))
    est = PoseEstimator(camera).estimate(rgb, depth)
    assert not est.valid and "cap(s) 3 not seen" in est.reason


def test_strain_lengths_that_contradict_the_image_make_the_frame_invalid(camera, rng):
    # A broken strain sensor (all lengths 40 mm too long) cannot be reconciled with rigid rods
    # and the seen caps: the optimiser's answer is rejected, not printed and used.
    caps = endcaps_at_pose(0.0, 0.0, 0.5)
    rgb, depth = render_frame(camera, caps, rng=rng)
    est = PoseEstimator(camera).estimate(rgb, depth, strain_from_endcaps(caps) + 40.0)
    assert not est.valid
    assert "strain" in est.reason or "moved" in est.reason or "rod" in est.reason


def test_lost_and_found_reinitialises_without_clicks(camera, rng):
    tracker = PoseEstimator(camera)
    first = endcaps_at_pose(-0.3, 0.0, 0.0, (0, 2, 5))
    rgb, depth = render_frame(camera, first, rng=rng)
    _check(tracker.estimate(rgb, depth, frame=0), first)
    assert tracker.tracking
    for k in range(1, 5):  # robot carried out of view
        rgb, depth = render_frame(camera, None, rng=rng)
        assert not tracker.estimate(rgb, depth, frame=k).valid
    assert not tracker.tracking
    # Put back somewhere else, on another face and heading: found again from this frame alone.
    second = endcaps_at_pose(0.4, 0.2, 2.4, (1, 2, 5))
    rgb, depth = render_frame(camera, second, rng=rng)
    est = tracker.estimate(rgb, depth, frame=5)
    _check(est, second)
    assert est.ground_face == (1, 2, 5)


def test_tracking_follows_a_rolling_robot(camera, rng):
    tracker = PoseEstimator(camera)
    for k, x in enumerate(np.linspace(-0.3, 0.3, 5)):
        caps = endcaps_at_pose(float(x), 0.1, 0.3 + 0.1 * k, (0, 2, 5))
        rgb, depth = render_frame(camera, caps, rng=rng)
        _check(tracker.estimate(rgb, depth, frame=k), caps)


def test_mismatched_image_size_is_invalid_with_reason(camera, rng):
    caps = endcaps_at_pose(0, 0, 0)
    rgb, depth = render_frame(camera, caps, rng=rng)
    est = PoseEstimator(camera).estimate(rgb[:100], depth[:100])
    assert not est.valid and "does not match" in est.reason


def test_cap_coloured_objects_on_the_floor_are_not_taken_for_caps(camera, rng):
    # A green box and a small red post in view: not spheres of the cap's size at rod length from
    # a partner, so they do not displace the real caps.
    caps = endcaps_at_pose(-0.2, 0.1, 0.8, (0, 2, 5))
    green, red = (30, 165, 132), (205, 22, 38)
    obstacles = [Obstacle("box", (0.45, -0.2), size=(0.2, 0.15), height_m=0.1, rgb=green),
                 Obstacle("circle", (0.4, 0.3), radius=0.03, height_m=0.05, rgb=red)]
    rgb, depth = render_frame(camera, caps, obstacles, rng=rng)
    _check(PoseEstimator(camera).estimate(rgb, depth), caps)
