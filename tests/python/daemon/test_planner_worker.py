"""The planner's searches in a worker process (daemon/planner_worker.py): the daemon gets the same
plans as from an in-process Planner, errors come back as themselves, and the worker ends with close().
Why it exists (the heartbeat margin under load) is measured by firmware/tools/heartbeat_gap_bench.py."""
import pytest
from tensegrity_base.commands.run import DEFAULT_COURSE, default_library
from tensegrity_base.course import load_course
from tensegrity_base.daemon.session import make_planner
from tensegrity_base.errors import InputError
from tensegrity_base.planner.library import load_library


@pytest.fixture(scope="module")
def course_and_library():
    return load_course(DEFAULT_COURSE), load_library(default_library())


def test_the_worker_plans_what_the_daemon_would_and_replans_from_the_loops_last_result(course_and_library):
    course, library = course_and_library
    here = make_planner(library, course)
    worker = make_planner(library, course, worker=True)
    try:
        a, b = here.plan(course.start, 10.0), worker.plan(course.start, 10.0)
        assert a.success and b.success
        assert b.primitives == a.primitives and b.poses == a.poses
        assert worker.last_result.primitives == b.primitives  # kept on the daemon's side
        # the loop commits to a plan by setting last_result; replan tracks it in the worker
        worker.last_result = a
        here.last_result = a
        pose = a.poses[1]
        ra, rb = here.replan(pose, 10.0), worker.replan(pose, 10.0)
        assert rb.success and rb.primitives == ra.primitives
        # the daemon's own queries are answered here, without a round trip
        assert worker.motions.names == here.motions.names and worker.config == here.config
        with pytest.raises(InputError, match="measured pose must be three finite numbers"):
            worker.replan((float("nan"), 0.0, 0.0))
    finally:
        worker.close()
    assert not worker._proc.is_alive()
