"""`tensegrity-base pose FRAMES_DIR --camera camera.json --json` on a rendered frames folder."""
import json
import subprocess
import sys

import numpy as np
import pytest
from tensegrity_base.render.dataset import write_synthetic_folder
from tensegrity_base.render.resting import endcaps_at_pose


def _pose(*args):
    return subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "pose", *map(str, args)],
                          capture_output=True, text=True, timeout=180)


@pytest.fixture(scope="module")
def frames(tmp_path_factory, camera):
    folder = tmp_path_factory.mktemp("pose_cli") / "frames"
    scenes = [endcaps_at_pose(0.1 * k, 0.0, 0.5 * k, (0, 2, 5)) for k in range(3)] + [None]
    write_synthetic_folder(folder, camera, scenes, rng=np.random.default_rng(5))
    return folder, scenes


def test_one_json_line_per_frame_with_the_contract_fields(frames):
    folder, scenes = frames
    r = _pose(folder, "--camera", folder / "camera.json", "--json")
    assert r.returncode == 0, r.stderr
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    assert [d["frame"] for d in lines] == [0, 1, 2, 3]
    for doc, caps in zip(lines, scenes, strict=True):
        assert {"frame", "valid", "endcaps_m", "confidence", "pose", "ground_face", "timestamp_s"} <= set(doc)
        if caps is None:
            assert doc["valid"] is False and doc["pose"] is None
        else:
            assert doc["valid"] is True, doc["reason"]
            assert np.median(np.linalg.norm(np.array(doc["endcaps_m"]) - caps, axis=1)) < 0.01
            assert doc["ground_face"] == [0, 2, 5]


def test_table_output_and_no_strain(frames):
    folder, _ = frames
    r = _pose(folder, "--no-strain", "--limit", "2")
    assert r.returncode == 0, r.stderr
    rows = r.stdout.splitlines()
    assert rows[0].split()[:2] == ["frame", "valid"] and len(rows) == 3


def test_bad_input_exits_2_with_a_plain_message(tmp_path, frames):
    r = _pose(tmp_path / "missing")
    assert r.returncode == 2 and "frames folder not found" in r.stderr and "Traceback" not in r.stderr
    folder, _ = frames
    bad = tmp_path / "cam.json"
    bad.write_text(json.dumps({"version": 99}))
    r = _pose(folder, "--camera", bad)
    assert r.returncode == 2 and "field 'version' is 99" in r.stderr


def test_a_damaged_later_frame_is_reported_and_the_run_goes_on(tmp_path, camera):
    import cv2

    folder = tmp_path / "frames"
    write_synthetic_folder(folder, camera, [endcaps_at_pose(0, 0, 0)] * 3, rng=np.random.default_rng(1))
    cv2.imwrite(str(folder / "depth" / "000001.png"), np.zeros((camera.height, camera.width), np.uint16))
    r = _pose(folder, "--json")
    assert r.returncode == 2
    docs = [json.loads(line) for line in r.stdout.splitlines()]
    assert [d["valid"] for d in docs] == [True, False, True]
    assert "all-zero depth" in docs[1]["reason"] and "all-zero depth" in r.stderr
