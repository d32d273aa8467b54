"""Observability (issue 20 item 6): datagrams a strut rejects, per codec error, and oversized ones
are counted on the strut, reported in its HEALTH frames, shown in the daemon's health records and
printed in strut-sil's exit line."""
import json
import socket

import pytest
from tensegrity_base.daemon.session import run_session

pytestmark = pytest.mark.slow


def test_rejected_and_oversized_datagrams_reach_the_health_records(strut_sil, one_primitive_sil_spec, tmp_path):
    spec = one_primitive_sil_spec

    def attack(ctx):
        port = ctx["robot"].struts.ports[0]
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.sendto(bytes(300), ("127.0.0.1", port))           # oversized
        s.sendto(bytes(range(40)), ("127.0.0.1", port))     # not a frame: BAD_MAGIC
        s.sendto(b"TG", ("127.0.0.1", port))                # TRUNCATED
        s.close()
        ctx["link"].clock.sleep(1.2)  # a HEALTH frame (1 Hz) after them (stepped seconds)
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
