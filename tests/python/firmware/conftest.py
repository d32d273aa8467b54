"""Shared fixtures of the firmware's Python tests: the strut-sil binary (built on demand)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.sil.launcher import find_strut_sil

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def strut_sil() -> Path:
    """The strut-sil executable: $TG_STRUT_SIL or build/host/firmware (CMake builds it here when missing)."""
    try:
        return find_strut_sil()
    except InputError:
        pass
    build = REPO / "build" / "host"
    if not (build / "build.ninja").exists():
        subprocess.run(["cmake", "-S", str(REPO), "-B", str(build), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Debug"],
                       check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build), "--target", "strut-sil", "-j2"], check=True, capture_output=True)
    return find_strut_sil()
