"""One tendon-length convention (tensegrity_base.tendon_length): one configuration of end caps,
taken through every layer that measures a tendon, gives the same nine numbers.

Layers: the robot file's convention itself; the pose estimator's strain model (pose.geometry); the
SIL renderer's strain files, written and read back; the simulator's read-out (when the offline sim
tool is installed); and the strut firmware, fed by the SIL plant the MPR121 counts of those lengths
through the robot file's calibration, reporting lengths in TELEMETRY. Plus the places that only hold
numbers in the convention: the gait tables, the firmware limits, the libraries' recorded setting,
and the calibration files, which record the convention and are refused in another one.
"""
from __future__ import annotations

import importlib.util
import json
import secrets
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from tensegrity_base.data_files import robot_file
from tensegrity_base.errors import InputError
from tensegrity_base.robot_description import parse_robot
from tensegrity_base.sil.plant_port import free_udp_port
from tensegrity_base.tendon_length import TendonLength, tendon_length

ROOT = Path(__file__).resolve().parents[3]
ROBOT = robot_file("open_source_platform")
COUNTS_PF = 42.0 * 1.0 * 1024.0 / 3.3  # MPR121 counts x pF at 42 uA, 1 us, 3.3 V (firmware/README.md)


def _robot() -> dict:
    return json.loads(ROBOT.read_text())


def _caps() -> np.ndarray:
    """The robot file's start caps with each rod set to exactly the file's cap centre distance
    (the simulator rebuilds rods at that length), in metres (6, 3)."""
    doc = _robot()
    caps = np.asarray(doc["start_endcaps_m"], dtype=float)
    half = doc["rod"]["cap_centre_distance_m"] / 2
    for r in range(3):
        a, b = caps[2 * r], caps[2 * r + 1]
        mid, axis = (a + b) / 2, (a - b) / np.linalg.norm(a - b)
        caps[2 * r], caps[2 * r + 1] = mid + half * axis, mid - half * axis
    return caps


def _expected_mm() -> np.ndarray:
    pairs = np.asarray(_robot()["tendons"]["pairs"])
    return tendon_length(ROBOT).lengths_m(_caps(), pairs) * 1000.0


def test_the_robot_files_define_the_convention_and_the_published_builds_measure_centre_to_centre():
    for path in sorted(ROBOT.parent.glob("*.json")):
        convention = tendon_length(path)
        assert (convention.attachment, convention.site_offset_m) == ("centre_line", 0.0), path
        assert "THE tendon-length convention" in json.loads(path.read_text())["notes"]["site_offset_m"]
    caps, pairs = _caps(), np.asarray(_robot()["tendons"]["pairs"])
    centre = np.linalg.norm(caps[pairs[:, 0]] - caps[pairs[:, 1]], axis=1)
    assert np.allclose(_expected_mm(), centre * 1000.0, atol=1e-9)
    # a file that puts the points 17.5 mm in from each centre measures 35 mm less, and says so
    doc = _robot()
    doc["tendons"]["site_offset_m"] = 0.0175
    inset = parse_robot(doc, Path("inset.json")).tendon_length
    assert np.allclose(inset.lengths_m(caps, pairs) * 1000.0, centre * 1000.0 - 35.0, atol=1e-9)
    assert "a gap of 165 mm" in tendon_length(ROBOT).ruler_hint(200.0, 0.0175)
    assert "a gap of 200 mm" in inset.ruler_hint(200.0, 0.0175)


def test_a_robot_file_without_a_clear_convention_is_refused_by_field():
    doc = _robot()
    del doc["tendons"]["site_offset_m"]
    with pytest.raises(InputError, match="bad.json: missing field 'tendons.site_offset_m'"):
        parse_robot(doc, Path("bad.json"))
    doc["tendons"]["site_offset_m"] = 0.0
    doc["tendons"]["attachment"] = "glued"
    with pytest.raises(InputError, match="bad.json: field 'tendons.attachment' must be"):
        parse_robot(doc, Path("bad.json"))
    sites = TendonLength("sites", 0.0, "sites.json")
    with pytest.raises(InputError, match="sites.json: field 'tendons.attachment' is 'sites'"):
        sites.lengths_m(_caps(), np.asarray(_robot()["tendons"]["pairs"]))


def test_pose_estimator_and_sil_renderer_strain_files_give_the_robot_files_nine_numbers(tmp_path):
    from tensegrity_base.camera.frames import FramesFolder
    from tensegrity_base.camera.model import default_overhead_camera
    from tensegrity_base.pose.geometry import default_geometry
    from tensegrity_base.render.dataset import write_synthetic_folder

    expected = _expected_mm()
    geometry = default_geometry()
    assert geometry.tendon_offset_m == 2 * tendon_length(ROBOT).site_offset_m
    assert np.allclose(geometry.tendon_lengths(_caps()) * 1000.0, expected, atol=1e-9)
    caps = _caps() + np.array([1.0, 0.8, 0.0])  # somewhere on the floor under the camera
    camera = default_overhead_camera(center_xy=(1.0, 0.8))
    assert write_synthetic_folder(tmp_path / "frames", camera, [caps], strain_sigma_mm=0.0) == 1
    written = FramesFolder(tmp_path / "frames").read(0).strain_mm
    assert np.allclose(written, expected, atol=1e-3)  # the files keep 3 decimals


@pytest.mark.torch
def test_the_simulators_read_out_gives_the_robot_files_nine_numbers():
    if importlib.util.find_spec("tensegrity_sim") is None:
        pytest.skip("the offline sim tool is not installed (scripts/setup.sh --no-torch)")
    import torch
    from tensegrity_sim.model import RobotModel
    from tensegrity_sim.physics import tendon_lengths
    from tensegrity_sim.robot import load_robot
    from tensegrity_sim.states import state_from_caps

    model = RobotModel.build(load_robot(ROBOT), dtype=torch.float64)
    state = state_from_caps(model, torch.tensor(_caps())[None])
    got = tendon_lengths(model, state)[0].numpy() * 1000.0
    assert np.allclose(got, _expected_mm(), atol=1e-6)


def test_the_strut_firmware_reports_the_robot_files_nine_numbers(tmp_path):
    """Three strut-sil processes on an external plant: each is given the MPR121 counts of its three
    sensed tendons' lengths (through the robot file's calibration, as the SIL plant does) and must
    report those lengths, to within what one count of the sensor resolves."""
    from tensegrity_base.link.keys import next_boot_id
    from tensegrity_base.link.link import StrutLink
    from tensegrity_base.link.provision import push_calibration
    from tensegrity_base.sil.launcher import StrutSilProcesses, find_strut_sil

    doc = _robot()
    m, b = np.asarray(doc["sensors"]["cal_m_pF_per_mm"]), np.asarray(doc["sensors"]["cal_b_pF"])
    sensed = {s: [int(t) for t in tendons] for s, tendons in _sensors_read_by_strut().items()}
    expected = _expected_mm()
    counts = {s: [int(np.rint(COUNTS_PF / (m[t] * expected[t] + b[t]))) for t in ts] for s, ts in sensed.items()}
    key = secrets.token_bytes(32)
    (tmp_path / "robot.key").write_text(key.hex() + "\n")
    link = StrutLink(key, next_boot_id())  # the base station's own link
    plants = {}
    for s in range(3):
        plant = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        plant.bind(("127.0.0.1", 0))
        plant.setblocking(False)
        plants[s] = (plant, free_udp_port())
    procs = StrutSilProcesses(find_strut_sil(), tmp_path / "robot.key", link.port, tmp_path, {s: 0 for s in range(3)},
                              args_for={s: ["--plant", f"udp:{port}"] for s, (_, port) in plants.items()})
    stop = threading.Event()

    def feed():  # the plant's S lines (real clock: the strut uses the latest each tick)
        while not stop.is_set():
            for s, (plant, port) in plants.items():
                c = counts[s]
                plant.sendto(f"S 0 {c[0]} {c[1]} {c[2]}\n".encode(), ("127.0.0.1", port))
                try:
                    while True:
                        plant.recv(200)  # its M lines (disarmed: standby)
                except BlockingIOError:
                    pass
            stop.wait(0.005)

    feeder = threading.Thread(target=feed, daemon=True)
    try:
        procs.start()
        feeder.start()
        link.discover(timeout_s=10.0)
        push_calibration(link, {"m": [float(v) for v in m], "b": [float(v) for v in b]})
        time.sleep(1.0)  # a second of telemetry with that calibration
        got = np.full(9, np.nan)
        for s in range(3):
            tel = link.health[s].telemetry
            assert tel is not None and tel["raw_counts"] == counts[s], (s, tel)
            for t, dmm in zip(sensed[s], tel["length_dmm"], strict=True):
                got[t] = dmm / 10.0
    finally:
        stop.set()
        link.close()
        procs.stop()
        for plant, _ in plants.values():
            plant.close()
    # half a count either way, in mm at this length, plus the telemetry's 0.1 mm
    per_count_mm = (m * expected + b) ** 2 / (COUNTS_PF * m)
    assert np.all(np.abs(got - expected) <= 0.5 * per_count_mm + 0.1), (got, expected)


def test_gait_targets_firmware_limits_and_libraries_are_numbers_in_the_convention():
    from tensegrity_base.gaits import gait_targets_mm

    doc = _robot()
    # roll_100_100's last shape asks 200 mm; the strut's limits 100 / 240 mm bound 100 + pos x 140
    assert np.allclose(np.asarray(gait_targets_mm("roll_100_100", "0,2,5"))[-1], 200.0)
    assert (doc["pid"]["len_min_mm"], doc["pid"]["len_max_mm"]) == (100.0, 240.0)
    config = (ROOT / "firmware" / "core" / "config.cpp").read_text()
    assert "c.len_min_mm[m] = 100.0f;" in config and "c.len_max_mm[m] = 240.0f;" in config
    # the default library (the planner's) was made in the robot file's convention; the authors'
    # reproduction records its own (their simulator's sites, 7.75 mm in), so neither is ambiguous
    lib = json.loads((ROOT / "sim" / "libraries" / "open_source_platform_sim.json").read_text())
    assert lib["source"]["params"]["site_offset_m"] == tendon_length(ROBOT).site_offset_m
    assert lib["source"]["params"].get("attachment", "centre_line") == "centre_line"
    authors = json.loads((ROOT / "sim" / "libraries" / "open_source_platform_sim_authors_gait.json").read_text())
    assert authors["source"]["params"]["site_offset_m"] == pytest.approx(0.00775)


def test_calibration_files_record_the_convention_and_another_one_is_refused(tmp_path):
    from tensegrity_base.daemon.strain_cal import fit_line, update_robot_file
    from tensegrity_base.link.provision import load_calibration

    convention = tendon_length(ROBOT)
    base = {"m": [0.04] * 9, "b": [14.0] * 9}
    lengths = [220.0, 190.0, 160.0, 130.0, 100.0]
    fit = fit_line(0, lengths, [0.045 * L + 14.5 for L in lengths])
    path = tmp_path / "robot_calibration.json"
    update_robot_file(path, [fit], base, convention)
    written = json.loads(path.read_text())["strain_calibration"]
    assert written["tendon_length"] == {"attachment": "centre_line", "site_offset_m": 0.0}
    assert load_calibration(path)["m"][0] == pytest.approx(0.045)
    other = TendonLength("centre_line", 0.0175, "surface.json")
    with pytest.raises(InputError, match="field 'tendon_length'"):
        update_robot_file(path, [fit], base, other)
    doc = json.loads(path.read_text())
    doc["strain_calibration"]["tendon_length"] = other.describe()
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"robot_calibration.json: field 'tendon_length' is .*re-calibrate"):
        load_calibration(path)


def _sensors_read_by_strut() -> dict[int, list[int]]:
    from tensegrity_base.link.provision import sensors_of

    return {s: sensors_of(s) for s in range(3)}


def test_every_committed_sim_library_says_which_torch_and_numpy_made_it():
    for path in sorted((ROOT / "sim" / "libraries").glob("*.json")):
        versions = json.loads(path.read_text())["source"]["versions"]
        assert {"torch", "numpy"} <= set(versions), path
        # a library made before versions were recorded says so in words rather than guess
        assert all(versions[k] for k in ("torch", "numpy")) or "not recorded" in versions.get("note", ""), path
