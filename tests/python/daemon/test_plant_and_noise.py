"""The primitive-level SIL plant: library change plus Table II noise, faces, obstacle contact."""
import math
from pathlib import Path

import numpy as np
import pytest
from tensegrity_base.course import course_from_dict
from tensegrity_base.gaits import next_face_after
from tensegrity_base.planner.library import load_library
from tensegrity_base.sil.contact import contact
from tensegrity_base.sil.noise import PRESETS, noise_model
from tensegrity_base.sil.plant import PrimitivePlant, compose, relative

REF = Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "reference"


def lib():
    return load_library(REF / "primitive_tables.json")


def motions():
    return {p.name: tuple(p.mean) for p in lib().primitives}


def test_default_noise_matches_table_ii_flat_row_mean_errors():
    # shared/reference/README.md, Table II flat ground: 0.20 (read as 0.020 m) and 4.72 deg.
    plant = PrimitivePlant((0, 0, 0), "0,2,5", motions(), noise_model("flat"), np.random.default_rng(1),
                           next_face_after)
    pos, ang = [], []
    for _ in range(4000):
        s = plant.apply("roll_120_120")
        pos.append(math.hypot(s.after[0] - s.predicted[0], s.after[1] - s.predicted[1]))
        ang.append(abs(math.degrees(relative(s.predicted, s.after)[2])))
    assert np.mean(pos) == pytest.approx(0.020, rel=0.05)
    assert np.mean(ang) == pytest.approx(4.72, rel=0.05)


def test_presets_cover_every_table_ii_row_and_reject_unknown():
    assert {"flat", "drop", "incline", "granular"} <= set(PRESETS)
    assert math.degrees(PRESETS["incline"].ang_rad) == pytest.approx(19.37)
    with pytest.raises(ValueError, match="sand"):
        noise_model("sand")


def test_noise_free_plant_moves_exactly_by_the_library_mean_in_the_body_frame():
    m = motions()
    plant = PrimitivePlant((1.0, 0.5, math.pi / 2), "0,2,5", m, noise_model("none"), np.random.default_rng(0),
                           next_face_after)
    s = plant.apply("roll_100_100")
    dx, dy, dth = m["roll_100_100"]
    # Heading +90 deg: body x (forward roll) is world +y.
    assert s.after[0] == pytest.approx(1.0 - dy)
    assert s.after[1] == pytest.approx(0.5 + dx)
    assert relative(s.before, s.after) == pytest.approx((dx, dy, dth))
    assert compose(s.before, relative(s.before, s.after)) == pytest.approx(s.after)


def test_plant_follows_the_ground_face_table():
    plant = PrimitivePlant((0, 0, 0), "0,2,5", motions(), noise_model("none"), np.random.default_rng(0),
                           next_face_after)
    plant.apply("roll_100_100")
    assert plant.face == "1,2,4"  # robot_3bar.json next_face_after_forward_roll
    plant.apply("ccw")
    assert plant.face == "1,2,4"


def test_plant_reports_contact_with_an_obstacle_on_the_way():
    course = course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 3, "ymin": 0, "ymax": 2},
                               "obstacles": [{"type": "box", "center": [0.75, 1.0], "size": [0.1, 1.0], "yaw": 0}],
                               "start": [0.5, 1.0, 0.0], "goal": {"position": [2.5, 1.0], "tolerance": 0.33}})
    plant = PrimitivePlant(course.start, "0,2,5", motions(), noise_model("none"), np.random.default_rng(0),
                           next_face_after, collides=lambda p, f: contact(course, p, f))
    assert not contact(course, course.start, "0,2,5")
    steps = [plant.apply("roll_120_140") for _ in range(3)]
    assert any(s.collided for s in steps)
    assert plant.collisions >= 1
