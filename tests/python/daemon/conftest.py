"""Fixtures of the daemon tests: the strut-sil binary, a one-primitive SIL run spec."""
import os
from pathlib import Path

import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.sil.launcher import find_strut_sil


@pytest.fixture(scope="session")
def strut_sil() -> Path:
    """The strut-sil binary CMake built (CI builds it before pytest); skipped outside CI if absent."""
    try:
        return find_strut_sil()
    except InputError as exc:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must build strut-sil before the SIL tests: {exc}")
        pytest.skip(f"strut-sil not built: {exc}")


@pytest.fixture
def one_primitive_sil_spec(tmp_path: Path):
    """A RunSpec of `tensegrity-base run --robot sil --sil-camera truth --sil-clock stepped` that
    stops after one primitive, on an empty 2 m x 1.2 m course, with its run folder tmp_path/run (no
    plot). On the stepped clock: a hook that waits must use ctx["link"].clock.sleep()."""
    import argparse
    import json

    from tensegrity_base.commands.run import build_spec, register

    course = tmp_path / "c.json"
    course.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0.0, "xmax": 2.0, "ymin": 0.0, "ymax": 1.2},
                                  "obstacles": [], "start": [0.3, 0.6, 0.0],
                                  "goal": {"position": [1.8, 0.6], "tolerance": 0.33}}))
    p = argparse.ArgumentParser()
    register(p.add_subparsers())
    args = p.parse_args(["run", "--course", str(course), "--sil-camera", "truth", "--max-primitives", "1", "--sil-clock", "stepped",
                         "--tendon-speed", "3"])
    spec = build_spec(args, tmp_path / "run")
    spec.plot = False
    return spec
