"""`tensegrity-sim validate`: the strict SE(2) criteria, each mean's standard error, and misses within noise."""
import math
from dataclasses import replace
from pathlib import Path

import pytest
from tensegrity_base.planner.library import load_library
from tensegrity_sim.validation import compare, compare_one, load_published, summary

LIB = Path(__file__).resolve().parents[3] / "sim" / "libraries" / "open_source_platform_sim_authors_gait.json"
COV0 = [[0.0] * 3 for _ in range(3)]


def test_a_roll_is_judged_on_its_2d_translation_and_heading():
    pub = (0.20, -0.02, math.radians(-10.0))
    # dx exact but dy 0.06 m the other way: the dx-only check passed this, the 2-D one does not
    lateral = compare_one("roll_x", (0.20, 0.04, math.radians(-10.0)), COV0, 10, pub, True)
    assert lateral.forward_error == pytest.approx(0.0)
    assert lateral.translation_error == pytest.approx(0.06 / math.hypot(0.20, 0.02))
    assert not lateral.passed
    close = compare_one("roll_x", (0.18, -0.01, math.radians(-14.0)), COV0, 10, pub, True)
    assert close.passed
    assert not compare_one("roll_x", (0.18, -0.01, math.radians(-16.5)), COV0, 10, pub, True).passed


def test_a_turn_must_be_within_30_percent_of_the_published_angle():
    pub = (-0.03, 0.03, math.radians(20.0))
    assert compare_one("ccw", (0.0, 0.0, math.radians(25.0)), COV0, 10, pub, False).passed
    assert not compare_one("ccw", (-0.03, 0.03, math.radians(13.0)), COV0, 10, pub, False).passed  # right sign, 35 % short
    assert not compare_one("ccw", (-0.03, 0.03, math.radians(-20.0)), COV0, 10, pub, False).passed


def test_standard_errors_come_from_the_library_covariance_and_sample_count():
    lib = load_library(LIB, platform="open_source_platform")
    published = load_published("open_source_platform")
    rows = {r.name: r for r in compare(lib, published)}
    p, ref = lib.by_name("roll_100_100"), published.by_name("roll_100_100").mean
    e = (p.mean[0] - ref[0], p.mean[1] - ref[1])
    u = (e[0] / math.hypot(*e), e[1] / math.hypot(*e))
    var = u[0] ** 2 * p.cov[0][0] + 2 * u[0] * u[1] * p.cov[0][1] + u[1] ** 2 * p.cov[1][1]
    assert rows["roll_100_100"].translation_se == pytest.approx(math.sqrt(var / p.samples) / math.hypot(ref[0], ref[1]))
    assert rows["roll_100_100"].heading_se_deg == pytest.approx(math.degrees(math.sqrt(p.cov[2][2] / p.samples)))
    assert 0 < rows["roll_100_100"].heading_se_deg < 6  # 48 samples: a few degrees, not the per-sample spread


def test_a_miss_is_within_noise_only_when_the_band_is_within_two_standard_errors():
    lib = load_library(LIB, platform="open_source_platform")
    row = compare(lib, load_published("open_source_platform"))[0]
    near = replace(row, translation_error=0.27, translation_se=0.015, heading_error_deg=0.0, passed=False)
    far = replace(near, translation_se=0.005)
    turned = replace(near, translation_error=0.0, heading_error_deg=9.0, heading_se_deg=1.0)
    assert near.within_noise and not far.within_noise and not turned.within_noise
    assert "within 2 SE" in near.row() and "MISS" in far.row()
    assert summary([near, far, row]).endswith("1 more within 2 standard errors of them")
