"""Fixtures of the view tests: the strut-sil binary and a headless system Chromium (playwright).

Outside CI a missing piece skips the tests that need it; in CI (CI=true) it fails them, since
scripts/setup.sh installs both (Debian's chromium, playwright from base_station[dev])."""
import os
import shutil
from pathlib import Path

import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.sil.launcher import find_strut_sil

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run"]


def _missing(what: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI must provide {what} (scripts/setup.sh installs it)")
    pytest.skip(f"{what} not installed")


@pytest.fixture(scope="session")
def strut_sil() -> Path:
    try:
        return find_strut_sil()
    except InputError as exc:
        _missing(f"strut-sil ({exc})")


@pytest.fixture(scope="module")
def browser():
    """A headless Chromium: Debian's /usr/bin/chromium driven by playwright (no downloaded browser)."""
    exe = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(exe).is_file():
        _missing("Debian's chromium (/usr/bin/chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("playwright (pip, base_station[dev])")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_FLAGS)
        yield b
        b.close()
