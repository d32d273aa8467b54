"""What the robot runs for a primitive: the gait, then back to the 200 mm rest shape.

Every gait ends on all-ones (100 + RANGE per tendon), so without the return a RANGE-140 roll left the
robot at 240 mm and the next primitive started from a shape the library never starts from.
"""
import pytest
from tensegrity_base.dispatch.load import driven_tendons, load_messages, n_steps
from tensegrity_base.gaits import PRIMITIVE_NAMES, execution_targets_mm, gait_targets_mm, rest_shape_mm


def test_rest_shape_is_the_rest_gait_at_range_100():
    assert rest_shape_mm() == [200.0] * 6


@pytest.mark.parametrize("name", PRIMITIVE_NAMES)
@pytest.mark.parametrize("face", ["0,2,5", "1,2,5", "0,3,4"])
def test_every_primitive_ends_at_the_rest_shape(name, face):
    rows = execution_targets_mm(name, face)
    gait = gait_targets_mm(name, face)
    assert rows[-1] == rest_shape_mm()
    assert rows[:len(gait)] == gait  # the gait itself is unchanged
    # only the gaits that end elsewhere get the extra shape
    assert len(rows) == len(gait) + (gait[-1] != rest_shape_mm())


def test_which_primitives_get_the_return():
    extra = sorted(n for n in PRIMITIVE_NAMES if len(execution_targets_mm(n)) > len(gait_targets_mm(n)))
    assert "roll_100_100" not in extra and "cw" not in extra and "ccw" not in extra
    assert extra == sorted(n for n in PRIMITIVE_NAMES if n.startswith("roll_") and n != "roll_100_100")


def test_struts_are_told_to_return_to_rest():
    msgs = load_messages(4, "roll_140_140", "1,3,4")
    assert n_steps("roll_140_140") == 4
    for s in driven_tendons():
        steps = msgs[s]["steps"]
        assert len(steps) == 4
        assert steps[2]["target_dmm"] == [2400, 2400]  # the gait's last shape, 240 mm
        assert steps[3]["target_dmm"] == [2000, 2000]  # then the rest shape
