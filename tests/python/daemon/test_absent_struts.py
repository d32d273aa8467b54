"""The interactive tools with no struts on the network (issue 20 item 9): a plain message naming
the missing struts and what to check, exit status 2, no traceback."""
import subprocess
import sys
from pathlib import Path

import pytest
from tensegrity_base.link.keys import write_key

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("tool", ["teleop", "calibrate-strain"])
def test_absent_struts_exit_2_with_a_message(tool, tmp_path):
    key = tmp_path / "robot.key"
    write_key(key)
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", tool, "--robot", "udp", "--key-file", str(key),
                        "--bind", "127.0.0.1:0", "--discover-timeout-s", "0.5"], capture_output=True, text=True,
                       timeout=60, cwd=ROOT, input="")
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert "strut 0, 1, 2 not found within 0.5 s" in r.stderr
    assert "powered" in r.stderr
