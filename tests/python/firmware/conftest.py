"""Shared fixtures of the firmware's Python tests: the sil_base helper module and strut-sil."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


def _load_sil_base():
    path = REPO / "firmware" / "tools" / "sil_base.py"
    spec = importlib.util.spec_from_file_location("tg_sil_base", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["tg_sil_base"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def sil_base():
    """firmware/tools/sil_base.py as a module."""
    return _load_sil_base()


@pytest.fixture(scope="session")
def strut_sil(sil_base) -> Path:
    """The strut-sil executable (built on demand in build/host when missing)."""
    exe = sil_base.strut_sil_binary()
    assert exe.exists(), f"strut-sil not found at {exe}"
    return exe
