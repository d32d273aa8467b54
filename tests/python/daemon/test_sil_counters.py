"""Observability (issue 20 item 6): datagrams a strut rejects, per codec error, and oversized ones
are counted on the strut, reported in its HEALTH frames, shown in the daemon's health records and
printed in strut-sil's exit line."""
import json
import socket
import time

import pytest
from tensegrity_base.commands.run import build_spec, register
from tensegrity_base.daemon.session import run_session

pytestmark = pytest.mark.slow


def test_rejected_and_oversized_datagrams_reach_the_health_records(strut_sil, tmp_path):
    import argparse

    course = tmp_path / "c.json"
    course.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0.0, "xmax": 2.0, "ymin": 0.0, "ymax": 1.2},
                                  "obstacles": [], "start": [0.3, 0.6, 0.0],
                                  "goal": {"position": [1.8, 0.6], "tolerance": 0.33}}))
    p = argparse.ArgumentParser()
    register(p.add_subparsers())
    args = p.parse_args(["run", "--course", str(course), "--sil-camera", "truth", "--max-primitives", "1",
                         "--tendon-speed", "3"])
    spec = build_spec(args, tmp_path / "run")
    spec.plot = False

    def attack(ctx):
        port = ctx["robot"].struts.ports[0]
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.sendto(bytes(300), ("127.0.0.1", port))           # oversized
        s.sendto(bytes(range(40)), ("127.0.0.1", port))     # not a frame: BAD_MAGIC
        s.sendto(b"TG", ("127.0.0.1", port))                # TRUNCATED
        s.close()
        time.sleep(1.2)  # a HEALTH frame (1 Hz) after them
    spec.on_started = attack
    run_session(spec)
    records = [json.loads(x) for x in (spec.run_dir / "log.jsonl").read_text().splitlines()]
    assert {r["strut"] for r in records if r["kind"] == "strut_health"} == {0, 1, 2}
    counters = next(r for r in reversed(records) if r["kind"] == "health")["struts"]["0"]["strut_counters"]
    assert counters["rx_oversized"] == 1, counters
    assert counters["rx_errors"] == {"BAD_MAGIC": 1, "TRUNCATED": 1}, counters
    assert counters["rx_ok"] > 50
    exit_line = (spec.run_dir / "sil" / "strut0.log").read_text()
    assert "rx_oversized 1 " in exit_line and "rx_bad_magic 1 " in exit_line and "rx_truncated 1 " in exit_line
