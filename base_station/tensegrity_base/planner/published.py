"""The published primitive tables as packaged library files (``data/libraries/published_<platform>.json``).

The authors' ``primitive_tables.json`` (packaged byte for byte under ``data/reference/``) is turned
into one file of our library format per build by the importer (``library.import_published``), and
its ``source`` block says where the numbers came from: the file, its SHA-256, the paper and the
importer's choices (frame rotation, durations, a covariance derived from Table II, library.TABLE_II_COV_RULE). The packaged files are made by::

    python -m tensegrity_base.planner.published            # rewrite them
    python -m tensegrity_base.planner.published --check    # exit 1 if one differs

and tests/python/planner/test_packaged_data.py checks they are what the importer makes now.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

from tensegrity_base.data_files import PACKAGE_DATA
from tensegrity_base.planner.library import import_published, library_to_dict

TABLES = "reference/primitive_tables.json"
PLATFORMS = ("open_source_platform", "original_platform", "reproduced_platform")
PAPER = ("the robot's published paper, Table I, and its authors' public repositories "
         "(data/reference/README.md)")


def published_dict(platform: str, data_dir: Path = PACKAGE_DATA) -> dict[str, Any]:
    """Our library format for one build of the published tables, with provenance in ``source``."""
    path = data_dir / TABLES
    raw = path.read_bytes()
    lib = import_published(json.loads(raw), platform, TABLES)
    doc = library_to_dict(lib)
    doc["source"] = {**doc["source"], "sha256": hashlib.sha256(raw).hexdigest(), "published_in": PAPER}
    doc["source"].pop("generated", None)  # the content depends on the table only, not on the day it was made
    return doc


def target(platform: str, data_dir: Path = PACKAGE_DATA) -> Path:
    return data_dir / "libraries" / f"published_{platform}.json"


def render(doc: dict[str, Any]) -> str:
    return json.dumps(doc, indent=1) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only compare; exit 1 when a packaged file differs")
    args = ap.parse_args(argv)
    stale = []
    for platform in PLATFORMS:
        text, out = render(published_dict(platform)), target(platform)
        if args.check:
            if not out.is_file() or out.read_text() != text:
                stale.append(str(out))
        else:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(text)
            print(f"wrote {out}")
    if stale:
        print("out of date (run python -m tensegrity_base.planner.published): " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
