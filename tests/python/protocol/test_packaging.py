"""A wheel of tensegrity_protocol carries a byte-identical copy of protocol/messages.json and uses it
when there is no checkout around it (the build hook in protocol/python/setup.py)."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_wheel_ships_an_identical_table_and_uses_it(tmp_path):
    src = tmp_path / "protocol"
    shutil.copytree(ROOT / "protocol" / "python", src / "python",
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    shutil.copyfile(ROOT / "protocol" / "messages.json", src / "messages.json")
    out = tmp_path / "wheel"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                        "-w", str(out), str(src / "python")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    wheel, = out.glob("*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as z:
        assert z.read("tensegrity_protocol/messages.json") == (ROOT / "protocol" / "messages.json").read_bytes()
        z.extractall(site)
    probe = ("from tensegrity_protocol.table import default_table, table_path; "
             "print(table_path()); print(hex(default_table().hash))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path,
                       env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    path, digest = r.stdout.split()
    assert Path(path) == site / "tensegrity_protocol" / "messages.json"
    assert digest == "0x424e5bf3"
