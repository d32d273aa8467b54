"""Fixtures of the daemon tests: the strut-sil binary."""
import os
from pathlib import Path

import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.sil.launcher import find_strut_sil


@pytest.fixture(scope="session")
def strut_sil() -> Path:
    """The strut-sil binary CMake built (CI builds it before pytest); skipped outside CI if absent."""
    try:
        return find_strut_sil()
    except InputError as exc:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must build strut-sil before the SIL tests: {exc}")
        pytest.skip(f"strut-sil not built: {exc}")
