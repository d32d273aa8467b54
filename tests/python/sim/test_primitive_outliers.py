"""Non-physical samples are left out of a primitive's mean and covariance, and counted in the library.

Synthetic samples (no rollouts): 15 ordinary roll_140_140 samples about the published 0.2 m forward,
plus the kind of outlier the simulator once produced (thrown 2.4 m, shared/reference/primitive_tables.json
has every primitive within 0.26 m).
"""
import json

import numpy as np
import pytest
from tensegrity_base.planner.library import load_library, save_library
from tensegrity_sim.primitives import (
    Perturbation,
    PlausibilityBounds,
    PrimitiveSamples,
    build_library,
    implausible,
    to_primitive,
)
from tensegrity_sim.terrain import Flat


def _samples(name="roll_140_140", n=15, outliers=()):
    rng = np.random.default_rng(0)
    delta = np.column_stack([0.20 + 0.02 * rng.standard_normal(n), 0.01 * rng.standard_normal(n),
                             0.1 * rng.standard_normal(n)])
    height = np.full(n, 0.22)
    speed = np.full(n, 0.05)
    for d, h, v in outliers:
        delta = np.vstack([delta, d])
        height = np.append(height, h)
        speed = np.append(speed, v)
    m = len(delta)
    return PrimitiveSamples(name, delta, np.full(m, 5.0), height, np.zeros(m, bool), ["0,2,5"] * m,
                            ["0,2,5"] * m, speed)


def test_a_thrown_sample_is_excluded_from_mean_and_covariance():
    clean = _samples()
    dirty = _samples(outliers=[((-0.52 * 16, 2.35 * 16, 0.3), 1.9, 0.1)])
    assert implausible(dirty).tolist() == [False] * 15 + [True]
    a, b = to_primitive(clean), to_primitive(dirty)
    assert b.samples == 15
    assert np.allclose(a.mean, b.mean) and np.allclose(a.cov, b.cov)
    assert b.max_cap_height_m == pytest.approx(0.22)
    assert 0.15 < b.mean[0] < 0.25  # with the outlier in the mean, dx would be about -0.33 m


@pytest.mark.parametrize("outlier", [
    ((0.2, 0.0, 0.0), 0.22, 40.0),           # ends still flying
    ((0.2, 0.0, 0.0), 32.7, 0.05),           # thrown high during the rollout
    ((float("nan"), 0.0, 0.0), 0.22, 0.05),  # non-finite
    ((0.9, 0.5, 0.0), 0.22, 0.05),           # 1.03 m translation
])
def test_each_bound_excludes(outlier):
    s = _samples(outliers=[outlier])
    assert int(implausible(s).sum()) == 1
    assert to_primitive(s).samples == 15


def test_library_records_exclusions_per_primitive_and_loads_in_the_planner(model, params, tmp_path):
    samples = [_samples("roll_140_140", outliers=[((-8.3, 37.6, 0.3), 1.9, 0.1)]), _samples("roll_100_100")]
    lib = build_library("open_source_platform", samples, params, 0.01, Flat(), Perturbation(samples=16))
    path = tmp_path / "lib.json"
    save_library(lib, path)
    doc = json.loads(path.read_text())
    assert doc["source"]["excluded_samples"] == {"roll_140_140": 1, "roll_100_100": 0}
    assert doc["source"]["plausibility"]["max_translation_m"] == PlausibilityBounds().max_translation_m
    loaded = load_library(path, platform="open_source_platform")
    assert [p.samples for p in loaded.primitives] == [15, 15]
    assert loaded.by_name("roll_140_140").distance_m < 0.3


def test_all_samples_non_physical_is_an_error_naming_the_primitive():
    s = _samples(n=0, outliers=[((5.0, 0.0, 0.0), 0.2, 0.0)] * 2)
    with pytest.raises(ValueError, match="roll_140_140: all 2 samples are non-physical"):
        to_primitive(s)
