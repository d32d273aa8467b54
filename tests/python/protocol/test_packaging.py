"""A wheel of tensegrity_protocol carries a byte-identical copy of protocol/messages.json and uses it
when there is no checkout around it (the build hook in protocol/python/setup.py)."""
import importlib.util
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def _can_build_without_isolation() -> bool:
    """Whether this interpreter's own setuptools can build a wheel (pyproject.toml asks for >= 68;
    before 70.1 setuptools also needs the separate `wheel` package for bdist_wheel)."""
    try:
        import setuptools
    except ImportError:
        return False
    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    return (major, minor) >= (70, 1) or ((major, minor) >= (68, 0) and importlib.util.find_spec("wheel") is not None)


def pip_wheel_command(out: Path, source: Path) -> list[str]:
    """`pip wheel` of one source folder: offline with this venv's setuptools when it can build wheels,
    else in pip's isolated build environment (which fetches setuptools >= 68 from the index or pip's
    cache). A venv with setuptools 65 and no `wheel` failed with "invalid command 'bdist_wheel'"."""
    isolation = [] if not _can_build_without_isolation() else ["--no-build-isolation"]
    return [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", *isolation, "-w", str(out), str(source)]


def test_wheel_ships_an_identical_table_and_uses_it(tmp_path):
    src = tmp_path / "protocol"
    shutil.copytree(ROOT / "protocol" / "python", src / "python",
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    shutil.copyfile(ROOT / "protocol" / "messages.json", src / "messages.json")
    out = tmp_path / "wheel"
    r = subprocess.run(pip_wheel_command(out, src / "python"), capture_output=True, text=True)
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
    assert digest == "0x3608c7de"
