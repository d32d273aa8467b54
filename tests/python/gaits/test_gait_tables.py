"""The shared gait tables agree with shared/reference/robot_3bar.json and remap faces correctly."""
import json
from pathlib import Path

import pytest
from tensegrity_base.gaits import (
    PRIMITIVE_NAMES,
    GaitError,
    canonical_face,
    face_from_cap_heights,
    gait_targets_mm,
    known_faces,
    next_face_after,
    primitive_info,
    step_tolerances_mm,
    tables,
)

ROOT = Path(__file__).resolve().parents[3]
REF = (ROOT / "base_station" / "tensegrity_base" / "data" / "reference").resolve()


@pytest.fixture(scope="module")
def robot():
    return json.loads((REF / "robot_3bar.json").read_text())


@pytest.fixture(scope="module")
def endcaps():
    return json.loads((REF / "open_source_platform_primitive_endcaps.json").read_text())


def test_tables_equal_the_reference_file(robot):
    assert tables.GAITS_NORMALISED["roll"] == robot["gaits_normalised"]["roll"]
    assert tables.GAITS_NORMALISED["cw"] == robot["gaits_normalised"]["cw"]
    assert tables.GAITS_NORMALISED["ccw"] == robot["gaits_normalised"]["ccw"]
    assert tables.GAITS_NORMALISED["rest"] == [robot["gaits_normalised"]["rest"]]
    sym = robot["ground_face_symmetry"]
    assert tables.FACE_MAPPING == sym["mapping"]
    assert tables.NEXT_FACE_AFTER_FORWARD_ROLL == sym["next_face_after_forward_roll"]
    tol = robot["tendon_controller_as_published"]["done_tolerance_normalised"]
    assert tables.DONE_TOLERANCE_NORMALISED == tol["default"]
    assert tables.DONE_TOLERANCE_NORMALISED_LONG == tol["when_range_at_least_130"]


def test_eleven_primitives_match_the_published_library_names():
    published = json.loads((REF / "primitive_tables.json").read_text())["open_source_platform"]
    assert sorted(PRIMITIVE_NAMES) == sorted(published)
    assert len(PRIMITIVE_NAMES) == 11


def test_canonical_roll_targets_follow_the_normalisation():
    # pos = (L_mm - 100) / RANGE with RANGE A = 120 on tendons 0, 2, 4 and B = 140 on 1, 3, 5:
    # roll_120_140 row 0 is [1, 1, 0.1, 1, 1, 0.1] on the canonical face.
    rows = gait_targets_mm("roll_120_140", "0,2,5")
    assert rows[0] == pytest.approx([220, 240, 112, 240, 220, 114])
    assert rows[1] == pytest.approx([100, 240, 220, 100, 220, 114])
    assert rows[-1] == pytest.approx([220, 240, 220, 240, 220, 240])
    assert len(gait_targets_mm("cw")) == 4 and len(gait_targets_mm("ccw")) == 4


def test_face_remapping_takes_canonical_column_mapping_j():
    canon = gait_targets_mm("roll_100_100", "0,2,5")
    mapped = gait_targets_mm("roll_100_100", "1,2,4")
    mapping = tables.FACE_MAPPING["1,2,4"]
    for row_c, row_m in zip(canon, mapped, strict=True):
        assert row_m == [row_c[mapping[j]] for j in range(6)]
    # The short tendon of the first roll step moves from tendon 2 to tendon 1 on face 1,2,4.
    assert mapped[0][1] == pytest.approx(110) and mapped[0][2] == pytest.approx(200)


def test_tolerances_widen_for_long_ranges_and_follow_the_face():
    assert step_tolerances_mm("roll_100_100") == pytest.approx([15] * 6)
    assert step_tolerances_mm("roll_140_120") == pytest.approx([49, 18, 49, 18, 49, 18])
    # On another face each tolerance travels with its gait column, like the targets.
    mapping = tables.FACE_MAPPING["1,2,4"]
    canon = step_tolerances_mm("roll_140_120")
    assert step_tolerances_mm("roll_140_120", "1,2,4") == pytest.approx([canon[mapping[j]] for j in range(6)])


@pytest.mark.parametrize("name", ["roll_100_140", "roll_140_100", "roll_120_140", "roll_140_120"])
@pytest.mark.parametrize("face", ["0,2,5", "1,2,4", "0,3,4"])
def test_every_face_runs_the_same_physical_motion(name, face):
    # The robot's 3-fold symmetry renames caps 0->2->4, 1->3->5; the target a tendon gets on the
    # relabelled face must be the target its pre-image got on the original face.
    sym = (2, 3, 4, 5, 0, 1)
    pairs = [tuple(sorted(p)) for p in tables_pairs()]
    image = [pairs.index(tuple(sorted((sym[a], sym[b])))) for a, b in pairs[:6]]
    nxt = {"0,2,5": "1,2,4", "1,2,4": "0,3,4", "0,3,4": "0,2,5"}[face]
    here, there = gait_targets_mm(name, face), gait_targets_mm(name, nxt)
    for row_h, row_t in zip(here, there, strict=True):
        assert [row_t[image[t]] for t in range(6)] == pytest.approx(row_h)


def tables_pairs():
    return json.loads((REF / "robot_3bar.json").read_text())["tendons"]["pairs"]


def test_range_assignment_fits_the_authors_simulated_end_caps(endcaps, robot):
    # The published library was simulated by the authors: under A on tendons 0, 2, 4 every roll
    # ends with each actuated tendon (cap-centre distance) within a few mm of its longest target
    # 100 + RANGE; under robot_3bar.json's `primitive_ranges` (A on 0-2) some end tens of mm over it,
    # which a 1e5 N/m tendon cannot do.
    pairs = robot["tendons"]["pairs"]
    worst_ours, worst_documented = 0.0, 0.0
    for name, rec in endcaps.items():
        info = primitive_info(name)
        if info.gait != "roll":
            continue
        caps = rec["end_endcaps_dm"]
        for t in range(6):
            a, b = pairs[t]
            length_mm = 100.0 * sum((caps[a][k] - caps[b][k]) ** 2 for k in range(3)) ** 0.5  # dm -> mm
            worst_ours = max(worst_ours, length_mm - (100 + info.range_of_tendon_mm(t)))
            documented = info.ranges_mm[0] if t < 3 else info.ranges_mm[1]
            worst_documented = max(worst_documented, length_mm - (100 + documented))
    assert worst_ours < 5.0
    assert worst_documented > 20.0
    assert tables.RANGE_A_TENDONS == (0, 2, 4)


def test_three_forward_rolls_return_to_the_start_face():
    for face in known_faces():
        f = face
        for _ in range(3):
            f = next_face_after("roll_100_100", f)
        assert tables.FACE_MAPPING[f] == tables.FACE_MAPPING[face]


def test_turn_faces_agree_with_the_authors_simulated_end_caps(endcaps):
    def face_class(caps_dm):
        return tables.FACE_MAPPING.get(face_from_cap_heights([c[2] for c in caps_dm]))

    start = endcaps["roll_100_100"]["start_endcaps_dm"]
    # The authors' start state is tipping between faces 0,3,5 and 0,2,5 (same class): its lowest
    # three caps are 3, 2, 5, so name the class by the canonical face.
    start_class = tables.FACE_MAPPING["0,2,5"]
    for name in ("roll_100_100", "cw", "ccw"):
        assert endcaps[name]["start_endcaps_dm"] == start
        end_class = face_class(endcaps[name]["end_endcaps_dm"])
        assert end_class == tables.FACE_MAPPING[next_face_after(name, "0,2,5")], name
    assert face_class(endcaps["ccw"]["end_endcaps_dm"]) == start_class


def test_bad_names_raise_clear_errors():
    with pytest.raises(GaitError, match="roll_999"):
        gait_targets_mm("roll_999", "0,2,5")
    with pytest.raises(GaitError, match="ground face"):
        gait_targets_mm("cw", "0,1,2")
    with pytest.raises(GaitError, match="not three"):
        canonical_face("a,b,c")
    assert canonical_face(" 5, 0,2") == "0,2,5"
    assert primitive_info("roll_140_100").ranges_mm == (140, 100)
