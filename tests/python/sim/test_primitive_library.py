"""Primitive generation writes the planner's library format; validation against the published library."""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from tensegrity_base.planner.library import load_library, save_library
from tensegrity_sim.primitives import Perturbation, build_library, simulate_primitive
from tensegrity_sim.terrain import Flat
from tensegrity_sim.validation import compare, load_published

ROOT = Path(__file__).resolve().parents[3]
COMMITTED = ROOT / "sim" / "libraries" / "open_source_platform_sim.json"


@pytest.mark.slow
def test_generated_library_loads_in_the_planner_and_matches_published_directions(model, params, rest, tmp_path):
    gen = torch.Generator().manual_seed(0)
    names = ["roll_100_100", "roll_140_140", "cw", "ccw"]
    pert = Perturbation(samples=2)
    samples = [simulate_primitive(model, params, rest, n, Flat(), 0.01, pert, gen) for n in names]
    lib = build_library("open_source_platform", samples, params, 0.01, Flat(), pert)
    path = tmp_path / "lib.json"
    save_library(lib, path)
    doc = json.loads(path.read_text())
    assert doc["version"] == 1 and doc["kind"] == "tensegrity-primitive-library"
    assert doc["source"]["kind"] == "simulated" and doc["source"]["params"]["dt_s"] == 0.01
    loaded = load_library(path, platform="open_source_platform")
    assert loaded.names == names
    for p in loaded.primitives:
        assert p.samples == 2 * len(rest)
        assert p.duration_s > 2.0 and p.max_cap_height_m > 0.15
    published = load_published("open_source_platform")
    # What the physics gets right (README): rolls go forward by about the published distance, cw
    # backs off, ccw turns counter-clockwise (medians over faces and samples: single runs of this
    # chaotic tipping can be outliers). cw's clockwise turn is left to the committed library's
    # validation (24 samples): its heading scatters by about 40 deg per run, so the median of these
    # 6 samples has either sign depending on the last bits of the physics.
    by = {s.name: s for s in samples}
    for name in ("roll_100_100", "roll_140_140"):
        ratio = float(np.median(by[name].delta[:, 0])) / published.by_name(name).mean[0]
        assert 0.6 < ratio < 1.5
    assert np.median(by["cw"].delta[:, 0]) < -0.05
    assert np.median(by["ccw"].delta[:, 2]) > 0.05
    rows = {r.name: r for r in compare(loaded, published)}
    assert set(rows) == set(names)


def test_committed_library_is_complete_and_loads():
    lib = load_library(COMMITTED, platform="open_source_platform")
    assert sorted(lib.names) == sorted(load_published("open_source_platform").names)
    for p in lib.primitives:
        assert p.samples >= 3
        cov = p.cov
        assert all(cov[i][i] >= 0 for i in range(3))
        assert all(math.isclose(cov[i][j], cov[j][i], abs_tol=1e-12) for i in range(3) for j in range(3))
    assert lib.source["kind"] == "simulated"


def test_authors_start_is_their_unsettled_pose_with_balanced_prestress(model, params):
    from tensegrity_base.gaits import face_from_cap_heights
    from tensegrity_sim.physics import end_caps, tendon_lengths
    from tensegrity_sim.rest import authors_start

    starts = authors_start(model, params)
    assert list(starts) == ["0,2,5"]  # the authors' re-mapping: lower cap of each rod
    s = starts["0,2,5"]
    caps = end_caps(model, s)[0]
    assert face_from_cap_heights(caps[:, 2].tolist()) == "2,3,5"  # resting on four caps, not settled
    lengths_mm = tendon_lengths(model, caps.unsqueeze(0))[0, :6] * 1000
    # The authors' start shape (shared/reference endcaps file): actuated lengths 212/231/151/171/211/192 mm.
    assert lengths_mm.tolist() == pytest.approx([212, 231, 151, 171, 211, 192], abs=1.0)
    rest_mm = s.rest[0, :6] * 1000
    assert bool((rest_mm <= lengths_mm + 1e-9).all()) and bool((lengths_mm - rest_mm < 1.0).all())
