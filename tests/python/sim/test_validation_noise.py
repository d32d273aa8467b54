"""`tensegrity-sim validate` reports each mean's standard error and whether a miss is within noise."""
import math
from dataclasses import replace
from pathlib import Path

import pytest
from tensegrity_base.planner.library import load_library
from tensegrity_sim.validation import compare, load_published, summary

LIB = Path(__file__).resolve().parents[3] / "sim" / "libraries" / "open_source_platform_sim_authors_gait.json"


def test_standard_errors_come_from_the_library_covariance_and_sample_count():
    lib = load_library(LIB, platform="open_source_platform")
    published = load_published("open_source_platform")
    rows = {r.name: r for r in compare(lib, published)}
    p = lib.by_name("roll_100_100")
    assert rows["roll_100_100"].forward_se == pytest.approx(
        math.sqrt(p.cov[0][0] / p.samples) / abs(published.by_name("roll_100_100").mean[0]))
    assert rows["roll_100_100"].heading_se_deg == pytest.approx(math.degrees(math.sqrt(p.cov[2][2] / p.samples)))
    assert 0 < rows["roll_100_100"].heading_se_deg < 6  # 48 samples: a few degrees, not the per-sample spread


def test_a_miss_is_within_noise_only_when_the_band_is_within_two_standard_errors():
    lib = load_library(LIB, platform="open_source_platform")
    row = compare(lib, load_published("open_source_platform"))[0]
    near = replace(row, forward_error=0.27, forward_se=0.015, heading_error_deg=0.0, passed=False)
    far = replace(near, forward_se=0.005)
    turned = replace(near, forward_error=0.0, heading_error_deg=9.0, heading_se_deg=1.0)
    assert near.within_noise and not far.within_noise and not turned.within_noise
    assert "within 2 SE" in near.row() and "MISS" in far.row()
    assert summary([near, far, row]).endswith("1 more within 2 standard errors of them")
