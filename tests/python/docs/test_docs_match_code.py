"""Docs say what the code does: the demo's tendon speed, paths that exist, and no pointer to a file
outside the repository (the design notes a clone does not have)."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
TEXT_SUFFIXES = {".md", ".py", ".h", ".c", ".cpp", ".txt", ".sh", ".toml", ".cmake", ".yaml", ".ini", ".scad"}


def tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    files = [ROOT / p for p in out.split()]
    return [p for p in files if (p.suffix in TEXT_SUFFIXES or p.name in ("CMakeLists.txt", "run")) and p.is_file()]


def test_nothing_points_outside_the_repository():
    """shared/DESIGN.md and ../shared/reference are not in a clone; tests may compare with them, and
    the packaged reference README tells where its files came from, nothing else may name them."""
    allowed = {ROOT / "base_station" / "tensegrity_base" / "data" / "reference" / "README.md"}
    # ../shared/board-sdk is named on purpose: the board image's offline build input (skipped without it).
    pattern = re.compile(r"shared/DESIGN\.md|\.\./shared\b(?!/board-sdk)|shared/reference")
    offenders = [f"{p.relative_to(ROOT)}:{n}" for p in tracked_text_files()
                 if p not in allowed and "tests" not in p.relative_to(ROOT).parts
                 for n, line in enumerate(p.read_text(errors="replace").splitlines(), 1) if pattern.search(line)]
    assert offenders == []


def test_getting_started_names_the_tendon_speed_the_demo_uses():
    demo = (ROOT / "scripts" / "demo.sh").read_text()
    speed = re.search(r"--tendon-speed (\S+)", demo).group(1)
    guide = (ROOT / "docs" / "getting_started_sil.md").read_text()
    said = set(re.findall(r"`--tendon-speed (\S+)`, which the demo uses", guide))
    assert said == {speed}


def test_paths_named_in_cmake_comments_exist():
    for cmake in [ROOT / "CMakeLists.txt", *ROOT.glob("*/CMakeLists.txt"), *ROOT.glob("*/*/CMakeLists.txt")]:
        for n, line in enumerate(cmake.read_text().splitlines(), 1):
            if not line.lstrip().startswith("#"):
                continue
            for path in re.findall(r"\b((?:cmake|scripts|firmware|protocol|tests)/[\w./*-]*[\w*])", line):
                found = list(ROOT.glob(path)) if "*" in path else [ROOT / path] if (ROOT / path).exists() else []
                assert found, f"{cmake.relative_to(ROOT)}:{n} names {path}, which does not exist"
