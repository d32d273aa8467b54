"""Wheels that work away from the checkout.

* A wheel of tensegrity_protocol carries a byte-identical copy of protocol/messages.json and uses it
  when there is no checkout around it (the build hook in protocol/python/setup.py).
* The base-station wheel, installed into a fresh venv outside the repository, plans on its packaged
  default course and runs the SIL twin (strut-sil given by flag) with nothing but its package data.
"""
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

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
    from tensegrity_protocol.table import default_table

    assert digest == hex(default_table().hash)  # the table of this checkout (test_table pins its value)


def _copy_source(src: Path, dst: Path) -> Path:
    """A copy of a package's source folder, so the build leaves nothing in the checkout."""
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    return dst


def _strut_sil() -> Path | None:
    env = os.environ.get("TG_STRUT_SIL")
    exe = Path(env) if env else ROOT / "build" / "host" / "firmware" / "strut-sil"
    return exe if exe.is_file() and os.access(exe, os.X_OK) else None


SHORT_COURSE = """version: 1
boundary: {xmin: 0.0, xmax: 2.0, ymin: 0.0, ymax: 1.6}
obstacles:
  - {type: circle, center: [1.6, 0.3], radius: 0.1}
start: [0.4, 0.8, 0.0]
goal: {position: [1.0, 0.8], tolerance: 0.33}
"""


@pytest.mark.slow
def test_base_station_wheel_plans_and_runs_from_a_fresh_venv_outside_the_repository(tmp_path):
    # Build both wheels from copies of the sources (the protocol's build hook reads ../messages.json).
    (tmp_path / "protocol").mkdir()
    shutil.copyfile(ROOT / "protocol" / "messages.json", tmp_path / "protocol" / "messages.json")
    proto_src = _copy_source(ROOT / "protocol" / "python", tmp_path / "protocol" / "python")
    base_src = _copy_source(ROOT / "base_station", tmp_path / "base_station")
    wheels = tmp_path / "wheels"
    for src in (proto_src, base_src):
        r = subprocess.run(pip_wheel_command(wheels, src), capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr

    # A fresh venv outside the repository; the wheels go in with pip, offline. The third-party
    # dependencies (numpy, scipy, OpenCV, ...) are borrowed from this venv by a .pth line added
    # afterwards, so the test needs no network; that line only appends a folder to sys.path (the
    # .pth files in it, among them this checkout's editable installs, are not run).
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, capture_output=True)
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", *map(str, wheels.glob("*.whl"))],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    fresh_site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                capture_output=True, text=True, check=True).stdout.strip()
    Path(fresh_site, "borrowed-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    work = tmp_path / "elsewhere"  # no repository, no ../shared around it
    work.mkdir()
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "LANG": "C.UTF-8"}

    def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
        return subprocess.run(list(args), capture_output=True, text=True, cwd=work, env=env, timeout=timeout)

    probe = run(str(py), "-c", "import tensegrity_base, tensegrity_protocol; from tensegrity_base.data_files "
                "import default_course; print(tensegrity_base.__file__); print(tensegrity_protocol.__file__); "
                "print(default_course())")
    assert probe.returncode == 0, probe.stderr
    for line in probe.stdout.split():
        assert Path(line).is_relative_to(venv), f"{line} is not the installed wheel's"
    course = probe.stdout.split()[2]

    exe = str(venv / "bin" / "tensegrity-base")
    plan = run(exe, "plan", course, "--json")
    assert plan.returncode == 0, plan.stdout + plan.stderr
    doc = json.loads(plan.stdout.splitlines()[-1])
    assert doc["success"] and len(doc["primitives"]) > 10

    strut_sil = _strut_sil()
    if strut_sil is None:
        pytest.skip("strut-sil not built (cmake --build build/host --target strut-sil): the SIL half needs it")
    (work / "short.yaml").write_text(SHORT_COURSE)
    sil = run(exe, "run", "--robot", "sil", "--strut-sil", str(strut_sil), "--course", "short.yaml",
              "--tendon-speed", "3", "--log", "run", "--no-plot", "--json", timeout=240)
    assert sil.returncode == 0, sil.stdout + sil.stderr
    end = json.loads(sil.stdout.splitlines()[-1])
    assert end["success"] and end["reason"] == "goal reached", end
    assert (work / "run" / "log.jsonl").is_file() and (work / "run" / "summary.json").is_file()
