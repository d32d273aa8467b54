"""The top-level layout of shared/DESIGN.md, a README in each folder, and lint-clean Python."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
TOP_FOLDERS = ["firmware", "base_station", "sim", "hardware", "protocol", "tests", "docs"]


@pytest.mark.parametrize("folder", TOP_FOLDERS)
def test_top_level_folder_has_a_readme(folder):
    readme = ROOT / folder / "README.md"
    assert readme.is_file(), f"{folder}/README.md is missing"
    assert len(readme.read_text().split()) >= 20, f"{folder}/README.md says too little"


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    head = text[: text.find("\n## ", text.find("\n## ") + 1)]
    assert "bash scripts/demo.sh" in head and "bash scripts/test.sh" in head


def test_ci_runs_the_readme_test_command():
    assert "bash scripts/test.sh" in (ROOT / ".ci" / "run").read_text()


def test_python_sources_are_lint_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    r = subprocess.run([ruff, "check", "--no-cache", str(ROOT)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
