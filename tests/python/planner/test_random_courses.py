"""The benchmark's random course generator: reproducible, and placed by its stated rules."""
from __future__ import annotations

import numpy as np
from tensegrity_base.planner.random_courses import KEEP_OUT_M, disc_can_pass, rect_set, square_set


def test_same_seed_same_courses_and_rules_hold():
    a, rej_a = rect_set(6, 5, seed=11)
    b, rej_b = rect_set(6, 5, seed=11)
    assert [c.to_dict() for c in a] == [c.to_dict() for c in b] and rej_a == rej_b
    for c in a:
        assert len(c.obstacles) == 6 and c.goal_tolerance == 0.1
        assert c.start[:2] == (0.3, 0.8) and c.goal == (3.7, 0.8)
        pts = np.array([c.start[:2], c.goal])
        for o in c.obstacles:
            assert o.distance(pts).min() >= KEEP_OUT_M
            corners = o.corners()
            assert corners[:, 0].min() >= 0 and corners[:, 0].max() <= 4 and corners[:, 1].max() <= 1.6
        assert disc_can_pass(c)


def test_square_sets_scale_obstacles_with_area():
    courses, _ = square_set(6.0, 2, seed=3)
    assert all(len(c.obstacles) == round(36 * 4 / 6.4) for c in courses)
    assert courses[0].goal == (5.5, 5.5)


def test_aligned_sets_keep_the_rules_with_axis_aligned_boxes():
    courses, _ = rect_set(6, 4, seed=5, solvable=False, aligned=True)
    for c in courses:
        assert c.name.startswith("rect_4x1.6_6_aligned")
        pts = np.array([c.start[:2], c.goal])
        for o in c.obstacles:
            assert o.yaw == 0.0 and tuple(o.size) == (0.4, 0.27)
            assert o.distance(pts).min() >= KEEP_OUT_M


def test_every_committed_benchmark_course_uses_the_papers_box_size():
    # the paper's obstacles are 0.4 m x 0.27 m boxes (robot_3bar.json obstacle_size_m)
    import json
    from pathlib import Path

    from tensegrity_base.course import load_course_set
    from tensegrity_base.data_files import reference_file
    from tensegrity_base.planner.random_courses import BOX_SIZE_M

    robot = json.loads(reference_file("robot_3bar.json").read_text())
    assert tuple(robot["published_planner_defaults"]["obstacle_size_m"]) == BOX_SIZE_M == (0.4, 0.27)
    sets = Path(__file__).resolve().parents[3] / "base_station" / "bench" / "course_sets"
    for name in ("paper_as_drawn.json", "paper_aligned.json", "sil_six_box.json"):
        courses = [c for cs in load_course_set(sets / name).values() for c in cs]
        assert courses and all(tuple(o.size) == (0.4, 0.27) for c in courses for o in c.obstacles), name
