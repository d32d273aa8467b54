"""The SIL twin keeps the robot key out of run folders (issue 20 item 8): the struts' stored
configurations (which hold the key) are 0600 files in 0700 folders outside the run folder, and
nothing in the run folder contains the key, in hex or raw."""
import stat
from pathlib import Path

import pytest
from tensegrity_base.daemon.session import run_session

pytestmark = pytest.mark.slow


def test_a_sil_run_folder_carries_no_key_and_the_stored_configs_are_private(strut_sil, one_primitive_sil_spec, tmp_path):
    spec = one_primitive_sil_spec
    seen: dict = {}

    def look(ctx):
        robot, link = ctx["robot"], ctx["link"]
        root = Path(robot.struts.state_root)
        seen["root"] = root
        seen["key"] = link.key
        seen["modes"] = {str(f.relative_to(root)): stat.S_IMODE(f.stat().st_mode) for f in root.rglob("*")}
        seen["root_mode"] = stat.S_IMODE(root.stat().st_mode)
    spec.on_started = look
    run_session(spec)
    root, key = seen["root"], seen["key"]
    run = tmp_path / "run"
    assert run.resolve() not in root.resolve().parents
    assert seen["root_mode"] == 0o700
    for s in (0, 1, 2):
        assert seen["modes"][f"strut{s}"] == 0o700, seen["modes"]
        assert seen["modes"][f"strut{s}/strut_config.bin"] == 0o600, seen["modes"]
    assert seen["modes"]["robot.key"] == 0o600
    assert not root.exists(), "the private folder outlived the run"
    for f in run.rglob("*"):
        if f.is_file():
            data = f.read_bytes()
            assert key not in data and key.hex().encode() not in data, f"{f} holds the key"
