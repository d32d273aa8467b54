"""The synthetic RGB-D renderer: geometry of depth, colours, obstacles and the noise model."""
import numpy as np
import pytest
from tensegrity_base.camera.model import default_overhead_camera
from tensegrity_base.pose.geometry import default_geometry
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose
from tensegrity_base.render.scene import Obstacle


def test_floor_depth_and_cap_depth_match_geometry():
    cam = default_overhead_camera((0.0, 0.0), height_m=2.0)
    caps = endcaps_at_pose(0.0, 0.0, 0.0)
    rgb, depth = render_frame(cam, caps, noise=NoiseModel.none())
    assert rgb.dtype == np.uint8 and rgb.shape == (480, 640, 3) and depth.dtype == np.uint16
    # Straight down: depth is camera z, so every floor pixel reads the camera height.
    assert depth[20, 20] / cam.depth_scale == pytest.approx(2.0, abs=1e-3)
    assert depth[460, 600] / cam.depth_scale == pytest.approx(2.0, abs=1e-3)
    # The top of the highest cap: depth = height - (z + radius), at the cap's projected pixel.
    top = int(np.argmax(caps[:, 2]))
    uv, _ = cam.project(caps[top] + [0, 0, default_geometry().sphere_radius_m])
    z = depth[int(round(uv[0, 1])), int(round(uv[0, 0]))] / cam.depth_scale
    assert z == pytest.approx(2.0 - caps[top, 2] - default_geometry().sphere_radius_m, abs=0.003)


def test_obstacle_top_is_at_its_height():
    cam = default_overhead_camera((0.0, 0.0), height_m=2.0)
    _, depth = render_frame(cam, None, obstacles=[Obstacle("box", (0.0, 0.0), height_m=0.3)],
                            noise=NoiseModel.none())
    assert depth[int(cam.cy), int(cam.cx)] / cam.depth_scale == pytest.approx(1.7, abs=1e-3)
    _, depth = render_frame(cam, None, obstacles=[Obstacle("circle", (0.0, 0.0), radius=0.1, height_m=0.25)],
                            noise=NoiseModel.none())
    assert depth[int(cam.cy), int(cam.cx)] / cam.depth_scale == pytest.approx(1.75, abs=1e-3)


def test_obstacle_from_course_dict_checks_fields():
    ob = Obstacle.from_course({"type": "box", "center": [1.2, 0.8], "size": [0.4, 0.27], "yaw": 0.1})
    assert ob.kind == "box" and ob.size == (0.4, 0.27)
    with pytest.raises(ValueError, match="field 'type'"):
        Obstacle.from_course({"type": "cone", "center": [0, 0]})


def test_noise_model_adds_noise_dropouts_and_is_reproducible():
    cam = default_overhead_camera((0.0, 0.0))
    caps = endcaps_at_pose(0.1, 0.0, 1.0)
    clean_rgb, clean = render_frame(cam, caps, noise=NoiseModel.none())
    a = render_frame(cam, caps, rng=np.random.default_rng(7))
    b = render_frame(cam, caps, rng=np.random.default_rng(7))
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[0], b[0])
    noisy = a[1]
    both = (noisy > 0) & (clean > 0)
    diff_m = (noisy[both].astype(float) - clean[both]) / cam.depth_scale
    assert 0.001 < diff_m.std() < 0.01  # millimetre-level depth noise at 2.4 m
    assert (noisy == 0).mean() > (clean == 0).mean()  # missing depth (edges, random)
    assert np.abs(a[0].astype(int) - clean_rgb).mean() > 1.0


def test_hidden_cap_shows_no_cap_colour():
    cam = default_overhead_camera((0.0, 0.0))
    caps = endcaps_at_pose(0.0, 0.0, 0.0)
    rgb, _ = render_frame(cam, caps, noise=NoiseModel.none(), hidden_caps=(4,))
    uv, _ = cam.project(caps[4])
    u, v = uv[0]
    patch = rgb[int(v) - 2:int(v) + 3, int(u) - 2:int(u) + 3].reshape(-1, 3).astype(int)
    assert np.all(np.abs(patch[:, 2] - patch[:, 0]) < 10)  # grey, not blue
