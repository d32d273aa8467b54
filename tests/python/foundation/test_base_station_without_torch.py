"""The base station must install and run without torch: every module imports with torch blocked."""
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[3]

BLOCK_TORCH = """
import importlib.abc, sys
class _NoTorch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            raise ImportError("torch is blocked: the base station must not import it")
sys.meta_path.insert(0, _NoTorch())
"""


def base_station_modules() -> list[str]:
    import tensegrity_base

    names = ["tensegrity_base"]
    for info in pkgutil.walk_packages(tensegrity_base.__path__, prefix="tensegrity_base."):
        names.append(info.name)
    return names


def test_every_base_station_module_imports_with_torch_blocked():
    modules = base_station_modules()
    assert len(modules) >= 3
    code = BLOCK_TORCH + "".join(f"import {m}\n" for m in modules) + "print('ok')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "ok" in r.stdout


def test_blocker_really_blocks_torch():
    # The check above is only worth something if importing torch under the blocker fails.
    code = BLOCK_TORCH + "import torch"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "torch is blocked" in r.stderr


def test_base_station_and_protocol_do_not_depend_on_torch():
    for pkg in ("base_station", "protocol/python"):
        meta = tomllib.loads((ROOT / pkg / "pyproject.toml").read_text())["project"]
        deps = list(meta.get("dependencies", []))
        for extra in meta.get("optional-dependencies", {}).values():
            deps += extra
        assert not [d for d in deps if d.lower().startswith("torch")], f"{pkg} depends on torch"


def test_cli_lists_its_commands():
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "tensegrity-base" in r.stdout
    importlib.import_module("tensegrity_base.cli")
