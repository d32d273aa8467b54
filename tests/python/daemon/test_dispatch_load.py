"""LOAD_PRIMITIVE contents: each strut's two driven tendons, re-mapped by ground face, in 0.1 mm."""
import json
from pathlib import Path

import pytest
from tensegrity_base.dispatch.load import driven_tendons, load_messages, strut_tolerances_mm
from tensegrity_base.gaits import execution_targets_mm, step_tolerances_mm
from tensegrity_protocol.codec import encode
from tensegrity_protocol.frame import Frame, Header

REF = Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "reference"


def test_struts_drive_the_tendons_of_the_reference_robot():
    robot = json.loads((REF / "robot_3bar.json").read_text())
    table = robot["motors"]["strut_of_motor"]
    assert driven_tendons() == {s: tuple(table[str(s)]) for s in (0, 1, 2)}
    every = sorted(t for pair in driven_tendons().values() for t in pair)
    assert every == [0, 1, 2, 3, 4, 5]


@pytest.mark.parametrize("face", ["0,2,5", "1,2,4", "0,3,4"])
def test_each_strut_gets_its_tendons_targets_for_the_face(face):
    msgs = load_messages(3, "roll_120_100", face)
    rows = execution_targets_mm("roll_120_100", face)  # the gait, then the rest shape
    for s, (ta, tb) in driven_tendons().items():
        steps = msgs[s]["steps"]
        assert len(steps) == len(rows)
        for k, rec in enumerate(steps):
            assert rec["target_dmm"] == [round(rows[k][ta] * 10), round(rows[k][tb] * 10)]
            assert rec["tolerance_dmm"] > 0
        assert msgs[s]["primitive_id"] == 3


def test_faces_change_what_a_strut_is_told():
    a, b = load_messages(0, "roll_100_100", "0,2,5"), load_messages(0, "roll_100_100", "1,2,4")
    assert any(a[s]["steps"] != b[s]["steps"] for s in (0, 1, 2))


def test_load_messages_encode_within_the_frame_limit():
    for name in ("roll_140_140", "cw", "ccw"):
        for s, m in load_messages(1, name, "0,2,5").items():
            data = encode(Frame(Header("LOAD_PRIMITIVE", 0, s + 1, 1, 0, 1, 1, 1), m), bytes(32))
            assert len(data) <= 256


def test_unknown_face_is_refused_by_name():
    with pytest.raises(ValueError, match="9,9,9"):
        load_messages(0, "roll_100_100", "9,9,9")


def test_a_strut_holds_both_its_tendons_to_the_smaller_tolerance():
    # roll_100_140: RANGE 100 on tendons 0, 2, 4 (0.15 x 100 = 15 mm) and 140 on 1, 3, 5 (0.35 x 140 =
    # 49 mm, robot_3bar.json done_tolerance_normalised). Strut 2 drives tendons 0 and 5, and
    # LOAD_PRIMITIVE has one tolerance per step, so tendon 5 is held to 15 mm, not 49 mm.
    per_tendon = step_tolerances_mm("roll_100_140")
    assert per_tendon == pytest.approx([15, 49, 15, 49, 15, 49])
    applied = strut_tolerances_mm("roll_100_140")
    assert applied == pytest.approx([15, 49, 15, 49, 15, 15])
    for face in ("0,2,5", "1,2,4", "0,3,4"):
        applied = strut_tolerances_mm("roll_100_140", face)
        msgs = load_messages(0, "roll_100_140", face)
        for s, (ta, tb) in driven_tendons().items():
            sent = {rec["tolerance_dmm"] for rec in msgs[s]["steps"]}
            assert sent == {round(applied[ta] * 10)} and applied[ta] == applied[tb]


def test_equal_ranges_keep_every_tendons_own_tolerance():
    for name in ("roll_100_100", "roll_140_140", "cw", "ccw"):
        assert strut_tolerances_mm(name) == pytest.approx(step_tolerances_mm(name))
