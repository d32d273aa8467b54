"""The guides a lab needs exist, the index links them, and links inside docs/ and hardware/ resolve."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
DOCS = ROOT / "docs"
GUIDES = ["getting_started_sil.md", "architecture.md", "building_a_strut.md", "flashing_and_provisioning.md",
          "calibration.md", "first_closed_loop_run.md", "troubleshooting.md"]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
OWN_TREES = (ROOT / "docs", ROOT / "hardware")


def _slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    return {_slug(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", path.read_text(), flags=re.M)}


@pytest.mark.parametrize("page", GUIDES)
def test_guide_exists_is_substantial_and_indexed(page):
    text = (DOCS / page).read_text()
    assert len(text.split()) > 250, f"docs/{page} says too little"
    assert f"({page})" in (DOCS / "README.md").read_text(), f"docs/README.md does not link {page}"


def test_troubleshooting_covers_the_three_classic_failures():
    anchors = _anchors(DOCS / "troubleshooting.md")
    assert {"a-strut-that-does-not-appear", "a-tendon-that-does-not-reach-its-target",
            "tracking-that-drifts"} <= anchors


def test_provisioning_keeps_secrets_out_of_the_source():
    text = (DOCS / "flashing_and_provisioning.md").read_text()
    assert "pio device monitor" in text and "`help`" in text and "firmware/README.md" in text
    assert not re.search(r"\b[0-9a-f]{64}\b", text), "a real-looking key is printed in the guide"


def _links():
    for md in sorted({*DOCS.glob("**/*.md"), *(ROOT / "hardware").glob("**/*.md")}):
        for m in LINK.finditer(md.read_text()):
            target = m.group(1)
            dest = (md.parent / target.partition("#")[0]).resolve()
            # links out of docs/ and hardware/ (firmware/README.md, protocol/SPEC.md) belong to other parts
            if not re.match(r"^[a-z]+://", target) and any(dest.is_relative_to(t) for t in OWN_TREES):
                yield md, target


@pytest.mark.parametrize("md,target", list(_links()), ids=lambda v: v.name if isinstance(v, Path) else v)
def test_relative_links_into_docs_and_hardware_resolve(md, target):
    path_part, _, anchor = target.partition("#")
    dest = (md.parent / path_part).resolve() if path_part else md
    assert dest.exists(), f"{md.relative_to(ROOT)} links to missing {target}"
    if anchor and dest.suffix == ".md":
        assert anchor in _anchors(dest), f"{md.relative_to(ROOT)}: no heading for #{anchor} in {path_part or md.name}"


def _blocks(path: Path, lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", path.read_text(), flags=re.M | re.S)


def test_file_examples_in_the_guides_are_read_by_the_real_readers(tmp_path):
    # the colour-threshold example must load as a tracker config, the strain example as a calibration,
    # so the guide cannot drift from the formats the base station accepts
    from tensegrity_base.link.provision import load_calibration
    from tensegrity_base.pose.config import load_tracker_config

    page = DOCS / "calibration.md"
    (yaml_block,) = _blocks(page, "yaml")
    (tmp_path / "tracker.yaml").write_text(yaml_block)
    cfg = load_tracker_config(tmp_path / "tracker.yaml")
    assert cfg.hsv["red"][0][0] > cfg.hsv["red"][1][0], "the example shows red wrapping across hue 0"
    (json_block,) = _blocks(page, "json")
    (tmp_path / "strain.json").write_text(json_block)
    cal = load_calibration(tmp_path / "strain.json")
    assert len(cal["m"]) == len(cal["b"]) == 9


def test_every_yaml_and_json_block_parses():
    import json

    import yaml

    for md in sorted({*DOCS.glob("**/*.md"), *(ROOT / "hardware").glob("**/*.md")}):
        for block in _blocks(md, "yaml"):
            yaml.safe_load(block)
        for block in _blocks(md, "json"):
            json.loads(block)
