"""Frames folders and camera.json: round trip, the authors' layout, and every malformed input."""
import json

import cv2
import numpy as np
import pytest
from tensegrity_base.camera.frames import FramesFolder
from tensegrity_base.camera.model import load_camera, save_camera
from tensegrity_base.camera.sources import ReplaySource, open_source
from tensegrity_base.errors import InputError
from tensegrity_base.render.dataset import write_synthetic_folder
from tensegrity_base.render.resting import endcaps_at_pose


@pytest.fixture
def folder(tmp_path, camera):
    scenes = [endcaps_at_pose(0.0, 0.0, 0.3), None]
    write_synthetic_folder(tmp_path / "frames", camera, scenes, rng=np.random.default_rng(0))
    return tmp_path / "frames"


def test_round_trip_keeps_images_strain_and_truth(folder, camera):
    frames = list(ReplaySource(folder).frames())
    assert [f.index for f in frames] == [0, 1]
    first = frames[0]
    assert first.rgb.shape == (camera.height, camera.width, 3) and first.depth.dtype == np.uint16
    assert first.strain_mm.shape == (9,) and first.truth_endcaps_m.shape == (6, 3)
    assert frames[1].strain_mm is None and frames[1].truth_endcaps_m is None
    # Colour order: the PNG holds ordinary RGB order (red cap pixels have R > B when read by cv2 as BGR->RGB).
    png = cv2.cvtColor(cv2.imread(str(folder / "color" / "000000.png")), cv2.COLOR_BGR2RGB)
    assert np.array_equal(png, first.rgb)
    assert np.allclose(load_camera(folder / "camera.json").T_world_camera, camera.T_world_camera)


def _edit_camera(folder, **changes):
    data = json.loads((folder / "camera.json").read_text())
    data.update(changes)
    (folder / "camera.json").write_text(json.dumps(data))


def test_missing_folder_and_files(tmp_path, folder):
    with pytest.raises(InputError, match="frames folder not found"):
        FramesFolder(tmp_path / "nope")
    (folder / "depth" / "000001.png").unlink()
    with pytest.raises(InputError, match=r"no depth image for frame\(s\) \[1\]"):
        FramesFolder(folder)
    (folder / "camera.json").unlink()
    with pytest.raises(InputError, match="camera.json: camera file not found"):
        FramesFolder(folder)


@pytest.mark.parametrize("changes,message", [
    ({"version": 2}, "field 'version' is 2"),
    ({"fx": -1}, "field 'fx' must be positive"),
    ({"depth_scale": 0.5}, "field 'depth_scale'"),
    ({"T_world_camera": [[1, 0, 0], [0, 1, 0]]}, "field 'T_world_camera'"),
    ({"T_world_camera": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, "not a rigid transform"),
    ({"width": "640"}, "field 'width' must be a finite number"),
])
def test_bad_camera_json_names_the_field(folder, changes, message):
    _edit_camera(folder, **changes)
    with pytest.raises(InputError, match=message):
        FramesFolder(folder)


def test_mismatched_image_size(folder):
    small = np.zeros((100, 120, 3), np.uint8)
    cv2.imwrite(str(folder / "color" / "000000.png"), small)
    with pytest.raises(InputError, match=r"000000.png: image is 120x100 but the camera file says 640x480"):
        FramesFolder(folder).read(0)


def test_eight_bit_depth_is_refused(folder, camera):
    cv2.imwrite(str(folder / "depth" / "000000.png"), np.ones((camera.height, camera.width), np.uint8))
    with pytest.raises(InputError, match="expected a 16-bit single-channel PNG"):
        FramesFolder(folder).read(0)


def test_all_zero_depth_is_refused(folder, camera):
    cv2.imwrite(str(folder / "depth" / "000001.png"), np.zeros((camera.height, camera.width), np.uint16))
    with pytest.raises(InputError, match="000001.png: all-zero depth image"):
        FramesFolder(folder).read(1)


def test_wrong_depth_scale_is_detected(folder, camera):
    # Depth written in L515 units (4000 / m) but camera.json claiming millimetres.
    assert camera.depth_scale == 4000
    _edit_camera(folder, depth_scale=1000)
    with pytest.raises(InputError, match=r"field 'depth_scale' \(1000\) looks wrong \(about 4000"):
        FramesFolder(folder).read(0)


def test_bad_strain_file(folder):
    (folder / "strain" / "000000.json").write_text(json.dumps({"lengths_mm": [1, 2, 3]}))
    with pytest.raises(InputError, match="field 'lengths_mm' must hold 9"):
        FramesFolder(folder).read(0)
    (folder / "strain" / "000000.json").write_text(json.dumps({"version": 7, "lengths_mm": [1] * 9}))
    with pytest.raises(InputError, match="field 'version' is 7"):
        FramesFolder(folder).read(0)
    (folder / "strain" / "000000.json").write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        FramesFolder(folder).read(0)


def test_authors_layout_reads_sensor_lengths(tmp_path, folder, camera):
    authors = tmp_path / "authors"
    (authors / "color").mkdir(parents=True)
    (authors / "depth").mkdir()
    (authors / "data").mkdir()
    for sub in ("color", "depth"):
        (authors / sub / "0000.png").write_bytes((folder / sub / "000000.png").read_bytes())
    lengths = json.loads((folder / "strain" / "000000.json").read_text())["lengths_mm"]
    sensors = {str(i): {"length": v} for i, v in enumerate(lengths)}
    (authors / "data" / "0000.json").write_text(json.dumps({"sensors": sensors, "time": 12.5}))
    with pytest.raises(InputError, match="camera file not found"):
        FramesFolder(authors)
    save_camera(camera, tmp_path / "cam.json")
    frame = FramesFolder(authors, tmp_path / "cam.json").read(0)
    assert frame.strain_mm == pytest.approx(lengths)
    assert frame.timestamp_s == 12.5


def test_open_source_names_the_kinds(tmp_path):
    with pytest.raises(InputError, match="not one of replay, realsense, sim"):
        open_source("webcam")
    with pytest.raises(InputError, match="needs a|is needed"):
        open_source("realsense")


def test_realsense_without_pyrealsense2_says_how_to_install(tmp_path, camera):
    try:
        import pyrealsense2  # noqa: F401
        pytest.skip("pyrealsense2 is installed; this test covers the missing-driver message")
    except ImportError:
        pass
    save_camera(camera, tmp_path / "cam.json")
    with pytest.raises(InputError, match=r"needs pyrealsense2: pip install 'tensegrity-base\[realsense\]'"):
        open_source("realsense", tmp_path / "cam.json")
