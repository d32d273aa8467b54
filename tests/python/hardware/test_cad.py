"""hardware/cad: every printed part renders with OpenSCAD to a closed, non-empty STL sized from the robot file."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

CAD = Path(__file__).resolve().parents[3] / "hardware" / "cad"
FN = 24  # coarse circles keep the whole render under ~10 s; the geometry checks allow for facetting


@pytest.fixture(scope="module")
def cad(load_script):
    return load_script("cad/render_cad.py")


@pytest.fixture(scope="module")
def rendered(cad):
    # into build/ (CI keeps them there, never committed): what a lab prints, checked closed below
    out = CAD.parents[1] / "build" / "cad" / f"fn{FN}"
    out.mkdir(parents=True, exist_ok=True)
    return out, cad.render_all(out, fn=FN, progress=False)


def test_every_part_renders_to_a_closed_mesh(cad, rendered):
    out, results = rendered
    assert set(results) == set(cad.PARTS)
    for part, info in results.items():
        stl = out / f"{part}.stl"
        assert stl.stat().st_size > 1000 and info.facets >= 50, part
        assert info.closed, f"{part}.stl is not a closed (manifold) mesh"


def test_closed_mesh_check_catches_an_open_surface(cad, tmp_path):
    # one triangle missing from a tetrahedron: three edges are left with a single facet
    tet = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    faces = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)]
    def write(fs):
        body = "".join("facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in
                       (tet[i] for i in f)) + "endloop\nendfacet\n" for f in fs)
        path = tmp_path / f"t{len(fs)}.stl"
        path.write_text(f"solid t\n{body}endsolid t\n")
        return path
    assert cad.read_stl(write(faces)).closed
    assert not cad.read_stl(write(faces[:3])).closed


def test_parts_take_their_size_from_the_robot_file(rendered, robot):
    _, r = rendered
    cap_d = 2000 * robot["end_caps"]["sphere_radius_m"]
    assert r["end_cap"].size == pytest.approx((cap_d,) * 3, rel=0.02)
    m = robot["rod_mass_parts_kg"]
    assert r["motor_enclosure"].size == pytest.approx(
        (2000 * m["motor_assembly_radius_m"], 2000 * m["motor_assembly_radius_m"], 1000 * m["motor_assembly_length_m"]),
        rel=0.02)
    assert r["electronics_enclosure"].size[0] == pytest.approx(1000 * m["electronics_housing_length_m"], rel=0.01)
    assert r["winch"].size[0] > 2000 * robot["motors"]["winch_radius_m"], "winch flanges wider than the core"


def test_strut_parts_fit_between_the_end_caps(robot):
    # electronics (centred) and both motor enclosures (at the offset) must not overlap, and the motor
    # enclosure must end where the end-cap sphere starts (within 2 mm)
    m = robot["rod_mass_parts_kg"]
    half_electronics = m["electronics_housing_length_m"] / 2
    motor_start = m["motor_assembly_offset_from_centre_m"] - m["motor_assembly_length_m"] / 2
    motor_end = m["motor_assembly_offset_from_centre_m"] + m["motor_assembly_length_m"] / 2
    cap_surface = robot["end_caps"]["centre_to_centre_m"] / 2 - robot["end_caps"]["sphere_radius_m"]
    assert half_electronics < motor_start
    assert abs(motor_end - cap_surface) < 0.002


def test_a_bigger_end_cap_in_the_robot_file_gives_a_bigger_printed_cap(cad, robot, tmp_path):
    changed = json.loads(json.dumps(robot))
    changed["end_caps"]["sphere_radius_m"] = 0.020
    path = tmp_path / "robot.json"
    path.write_text(json.dumps(changed))
    r = cad.render_all(tmp_path / "out", robot=path, fn=FN, parts=("end_cap",), progress=False)
    assert r["end_cap"].size[0] == pytest.approx(40.0, rel=0.02)


def test_committed_params_match_the_generator(load_script, tmp_path):
    mp = load_script("cad/make_params.py")
    mp.write_params(tmp_path / "params.scad")
    assert (CAD / "params.scad").read_text() == (tmp_path / "params.scad").read_text(), \
        "re-run hardware/cad/make_params.py"


def test_a_scad_error_is_reported_with_the_part_name(cad, tmp_path, monkeypatch, robot):
    broken = tmp_path / "cad"
    broken.mkdir()
    for f in [*CAD.glob("*.scad"), CAD / "make_params.py"]:
        (broken / f.name).write_text(f.read_text())
    (tmp_path / "robot.json").write_text(json.dumps(robot))
    (broken / "winch.scad").write_text((CAD / "winch.scad").read_text().replace("winch_radius_mm", "winch_radius_typo"))
    monkeypatch.setattr(cad, "HERE", broken)
    with pytest.raises(cad.RenderError, match="winch.scad"):
        cad.render_all(tmp_path / "out", robot=tmp_path / "robot.json", fn=FN, parts=("winch",), progress=False)


def test_preview_draws_every_rendered_part(load_script, rendered, tmp_path):
    out, results = rendered
    preview = load_script("cad/preview.py")
    png = preview.contact_sheet([out / f"{p}.stl" for p in results], tmp_path / "parts.png")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
