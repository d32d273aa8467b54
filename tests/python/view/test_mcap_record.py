"""run.mcap: written beside log.jsonl as a run goes, read back with the `mcap` library's reader,
and checked against the JSON log record for record; a cut-short MCAP keeps what it has."""
import json
import math
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.view.mcap_read import decode_protobuf, read_mcap
from tensegrity_base.view.record import MCAP_NAME, RECORD_SCHEMA_NAME, FoxgloveRecorder, json_topic

ROOT = Path(__file__).resolve().parents[3]
COURSE = {"version": 1, "boundary": {"xmin": 0, "xmax": 2, "ymin": 0, "ymax": 1.2},
          "obstacles": [{"type": "box", "center": [1, 0.3], "size": [0.2, 0.2], "yaw": 0.3},
                        {"type": "circle", "center": [1.5, 0.9], "radius": 0.1}],
          "start": [0.3, 0.6, 0], "goal": {"position": [1.1, 0.6], "tolerance": 0.33}}
FOXGLOVE = {"/tf": "foxglove.FrameTransform", "/robot/pose": "foxglove.PoseInFrame",
            "/robot/endcaps": "foxglove.SceneUpdate", "/course": "foxglove.SceneUpdate",
            "/plan": "foxglove.SceneUpdate", "/camera/image": "foxglove.CompressedImage",
            "/camera/caps": "foxglove.ImageAnnotations"}


def records_of(run_dir: Path) -> list[dict]:
    return [json.loads(x) for x in (run_dir / "log.jsonl").read_text().splitlines() if x.strip()]


def check_against_log(run_dir: Path) -> tuple:
    """The MCAP's channels, schemas and counts match log.jsonl; returns (contents, records)."""
    m = read_mcap(run_dir / MCAP_NAME, keep_raw=("/camera/image", "/tf", "/plan"))
    assert m.complete, m.problems
    recs = records_of(run_dir)
    for topic, schema in FOXGLOVE.items():
        assert m.channels[topic]["schema"] == schema and m.channels[topic]["message_encoding"] == "protobuf"
    want = Counter(json_topic(r["kind"]) for r in recs)
    for topic, n in want.items():
        assert m.channels[topic] == {"schema": RECORD_SCHEMA_NAME, "schema_encoding": "jsonschema",
                                     "message_encoding": "json"}
        assert m.counts[topic] == n, topic
    # the JSON channels hold the log's records, in order, unchanged
    assert [r for t in ("/events", "/struts/telemetry", "/struts/health", "/struts/faults")
            for r in m.json_messages.get(t, [])] == \
        [r for t in ("/events", "/struts/telemetry", "/struts/health", "/struts/faults")
         for r in recs if json_topic(r["kind"]) == t]
    used = [r for r in recs if r["kind"] == "pose" and r.get("used") and r.get("valid")]
    assert m.counts["/tf"] == len(used) + sum(1 for r in used if r.get("truth"))
    assert m.counts["/robot/pose"] == sum(1 for r in recs if r["kind"] == "pose" and r.get("valid") and r.get("pose"))
    assert m.counts["/plan"] == sum(1 for r in recs if r["kind"] == "plan" and r.get("poses"))
    assert m.counts["/course"] == 1
    return m, recs


def test_a_logged_run_reads_back_from_the_mcap_record_for_record(tmp_path):
    log = RunLog(tmp_path, {"mode": "closed", "robot": "sil"}, observers=[FoxgloveRecorder(tmp_path)])
    log.save_json("course.json", COURSE)
    log.write("plan", success=True, primitives=["roll_100_100"], poses=[[0.3, 0.6, 0], [0.5, 0.6, 0]], time_s=0.01)
    for k in range(5):
        log.write("pose", valid=True, used=True, pose=[0.3 + 0.1 * k, 0.6, 0.1 * k], face="0,2,5",
                  truth=[0.3 + 0.1 * k, 0.61, 0.1 * k])
        log.write("telemetry", strut=k % 3, state="RUNNING", motor_cmd=[100, -50], fault_flags=0)
    log.write("pose", valid=False, used=False, pose=None, reason="no caps")
    log.write("strut_fault", strut=1, message={"fault_flags": 128, "cause": 7, "tendon": 0, "value": 0})
    log.frame(log._t0 + 0.5, b"\xff\xd8fake-jpeg\xff\xd9", {"camera": 0, "caps_px": [[10, 20], [30, 40]]})
    log.close(success=True, reason="goal reached", primitives=1, collisions=0)
    m, recs = check_against_log(tmp_path)
    assert m.counts["/struts/faults"] == 1 and m.counts["/struts/telemetry"] == 5
    assert m.counts["/robot/endcaps"] == 5  # one per valid pose with a face
    (img,) = decode_protobuf(m, "/camera/image")
    assert img.data == b"\xff\xd8fake-jpeg\xff\xd9" and img.format == "jpeg"
    tf = decode_protobuf(m, "/tf")
    robot = [t for t in tf if t.child_frame_id == "robot"]
    assert [round(t.translation.x, 6) for t in robot] == [round(0.3 + 0.1 * k, 6) for k in range(5)]
    assert 2 * math.atan2(robot[3].rotation.z, robot[3].rotation.w) == pytest.approx(0.3)
    (plan,) = decode_protobuf(m, "/plan")
    assert [(p.x, p.y) for p in plan.entities[0].lines[0].points] == [(0.3, 0.6), (0.5, 0.6)]
    assert m.metadata["run"]["mode"] == "closed" and m.metadata["outcome"]["reason"] == "goal reached"
    # log times are the run's wall clock: start wall_time + t
    t_start = m.log_times_ns["/events"][0] / 1e9
    assert t_start == pytest.approx(recs[0]["wall_time"] + recs[0]["t"], abs=1e-6)


def test_a_cut_short_mcap_is_reported_with_the_byte_and_keeps_its_messages(tmp_path):
    log = RunLog(tmp_path, {"mode": "closed"}, observers=[FoxgloveRecorder(tmp_path)])
    for k in range(2000):
        log.write("telemetry", strut=k % 3, state="RUNNING", motor_cmd=[k, -k], fault_flags=0, pad="x" * 200)
    log.close(success=False, reason="test")
    path = tmp_path / MCAP_NAME
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    m = read_mcap(cut)
    assert not m.complete
    assert str(cut) in m.problems[0] and "byte" in m.problems[0] and "kept the" in m.problems[0]
    assert 0 < m.counts["/struts/telemetry"] < 2000  # what was before the cut
    kept = m.json_messages["/struts/telemetry"]
    assert [r["motor_cmd"][0] for r in kept] == list(range(len(kept)))


@pytest.mark.slow
def test_a_sil_run_writes_run_mcap_with_camera_frames_and_prints_progress(strut_sil, tmp_path):
    course = tmp_path / "course.json"
    course.write_text(json.dumps(COURSE))
    run_dir = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "run", "--robot", "sil", "--course", str(course),
                        "--tendon-speed", "3", "--max-primitives", "4", "--log", str(run_dir), "--no-plot",
                        "--strut-sil", str(strut_sil)], capture_output=True, text=True, timeout=240, cwd=ROOT)
    assert r.returncode in (0, 1), r.stderr
    m, recs = check_against_log(run_dir)
    images = [im.data for im in decode_protobuf(m, "/camera/image")]
    assert images and all(im[:2] == b"\xff\xd8" for im in images)  # JPEG frames of the rendered camera
    assert m.counts["/camera/caps"] == len(images)
    prims = [x for x in recs if x["kind"] == "primitive"]
    lines = [x for x in r.stderr.splitlines() if x.startswith("[") and "] " in x and "pose" in x]
    assert len(lines) == len(prims) >= 1
    first = prims[0]
    assert first["name"] in lines[0] and f"{first['pose_after'][0]:.3f}" in lines[0]
    goal = COURSE["goal"]["position"]
    d = math.hypot(first["pose_after"][0] - goal[0], first["pose_after"][1] - goal[1])
    assert f"to goal {d:.2f} m" in lines[0]


def test_a_failing_observer_is_dropped_closed_and_the_log_goes_on(tmp_path, capsys):
    class Broken:
        closed = False

        def record(self, rec):
            if rec["kind"] == "plan":
                raise RuntimeError("viewer bug")

        def close(self):
            Broken.closed = True

    broken = Broken()
    log = RunLog(tmp_path, {"mode": "closed"}, observers=[broken, FoxgloveRecorder(tmp_path)])
    log.write("plan", success=True, poses=[[0, 0, 0], [1, 0, 0]])
    log.write("pose", valid=True, used=True, pose=[0.3, 0.6, 0.0], face="0,2,5")
    log.close(success=True, reason="goal reached")
    assert Broken.closed and "Broken stopped (record: RuntimeError('viewer bug'))" in capsys.readouterr().err
    assert [r["kind"] for r in records_of(tmp_path)] == ["start", "plan", "pose", "end"]
    assert read_mcap(tmp_path / MCAP_NAME).counts["/events"] == 4  # the other observer saw everything


def test_a_run_killed_mid_way_keeps_its_mcap_up_to_the_last_primitive(tmp_path):
    rec = FoxgloveRecorder(tmp_path)
    log = RunLog(tmp_path, {"mode": "closed"}, observers=[rec])
    for k in range(3):
        log.write("pose", valid=True, used=True, pose=[0.3 + 0.1 * k, 0.6, 0.0], face="0,2,5")
        log.write("primitive", name="roll_100_100", completed=True)
    log.write("pose", valid=True, used=True, pose=[0.7, 0.6, 0.0], face="0,2,5")  # after the last flush
    # the process dies here: nothing closes the writer; read what is on disk now
    m = read_mcap(tmp_path / MCAP_NAME)
    assert not m.complete and "cut short" in m.problems[0]
    assert m.counts["/tf"] == 3 and [r["kind"] for r in m.json_messages["/events"]][-1] == "primitive"
    rec.close()
