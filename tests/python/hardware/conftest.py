"""Shared helpers for the hardware tests: paths and loading the hardware/ scripts as modules."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
HARDWARE = ROOT / "hardware"
REFERENCE = (ROOT / "base_station" / "tensegrity_base" / "data" / "reference").resolve()


def load_script(relpath: str):
    """Import a script under hardware/ (not a package) as a module; cached in sys.modules."""
    path = HARDWARE / relpath
    name = "hw_" + relpath.replace("/", "_").removesuffix(".py")
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec and spec.loader, f"cannot load {path}"
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session", name="load_script")
def _load_script_fixture():
    """The loader, for tests: `mod = load_script("bom.py")`."""
    return load_script


@pytest.fixture(scope="session")
def robot() -> dict:
    """shared/reference/robot_3bar.json, the facts the hardware is sized from."""
    return json.loads((REFERENCE / "robot_3bar.json").read_text())


@pytest.fixture(scope="session")
def pin_map() -> dict:
    return json.loads((HARDWARE / "pin_map.json").read_text())
