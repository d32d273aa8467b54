"""The real strut firmware (three strut-sil processes on a stepped clock) runs a primitive on the
torch physics (tensegrity_sim.firmware_plant): the published forward roll, loaded by the base
station's own LOAD_PRIMITIVE for each face of the roll cycle, finishes every step in lockstep
without a fault, rolls the robot forward and leaves it on another face.

Robust properties only: a roll's end pose is chaotic (a 1e-12 m change moves it by centimetres),
but every firmware run here went 0.15-0.24 m forward (docs/sim_validation.md, "Real firmware on the
physics"), against the 0.08 m asserted. The run is on simulated time, so a loaded machine makes it
slower, never different. Ports are all chosen by the OS; the processes are stopped in a finally.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch

pytestmark = [pytest.mark.slow, pytest.mark.torch]

REPO = Path(__file__).resolve().parents[3]
REF = (REPO / "base_station" / "tensegrity_base" / "data" / "reference").resolve()
EXE = Path(os.environ.get("TG_STRUT_SIL") or REPO / "build" / "host" / "firmware" / "strut-sil")
needs_strut_sil = pytest.mark.skipif(not EXE.exists(), reason=f"strut-sil is not built ({EXE}); build it with "
                                     "`cmake --build build/host -j2 --target strut-sil`")


def test_counts_follow_the_reference_calibration_and_commands_reach_the_right_tendons():
    from tensegrity_sim.firmware_rig import COUNTS_PF, Wiring

    robot = json.loads((REF / "robot_3bar.json").read_text())
    cal = json.loads((REF / "strain_calibration_open_source_platform.json").read_text())
    w = Wiring.reference()
    lengths = np.array([200.0, 150.0, 120.0, 180.0, 110.0, 160.0, 290.0, 300.0, 270.0])
    counts = w.counts(lengths)
    for s in range(3):
        for e, t in enumerate(robot["motors"]["sensors_read_by_strut"][str(s)]):
            # the firmware reads L = (C - b) / m back (firmware/core/sensing.h): within one count
            back = (COUNTS_PF / counts[s, e] - cal["b"][t]) / cal["m"][t]
            one_count = (cal["m"][t] * lengths[t] + cal["b"][t]) ** 2 / (COUNTS_PF * cal["m"][t])
            assert abs(back - lengths[t]) <= one_count, (s, e, t, back)
    # motor m of strut s winds tendon strut_of_motor[s][m]; dir_flip * command > 0 lengthens in the
    # physics and the M line's positive unwinds, so each tendon is commanded to lengthen here
    flips = np.array(robot["motors"]["direction_flip_by_motor_varies_by_build"], dtype=float)
    m_cmds = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]])
    out = w.tendon_commands(m_cmds, np.zeros(3, dtype=bool), flips)
    for s in range(3):
        for m, t in enumerate(robot["motors"]["strut_of_motor"][str(s)]):
            assert flips[t] * out[t] == pytest.approx(m_cmds[s, m])
    standby = w.tendon_commands(m_cmds, np.array([False, True, False]), flips)
    assert all(standby[t] == 0.0 for t in robot["motors"]["strut_of_motor"]["1"])


@pytest.fixture(scope="module")
def sim():
    from tensegrity_sim.firmware_plant import default_simulator

    torch.set_num_threads(1)
    sim = default_simulator()   # 2.5 ms physics, one strut tick per 5 ms call
    assert (sim.dt, sim.substeps) == (0.005, 2)
    return sim


@needs_strut_sil
@pytest.mark.parametrize("face", ["0,2,5", "1,2,4", "0,3,4"])
def test_forward_roll_through_the_real_firmware_on_the_physics(sim, face):
    from tensegrity_sim.firmware_plant import run_on_firmware

    run = run_on_firmware("roll_100_100", face, sim, exe=EXE)
    logs = "\n".join(run.logs.values())[-1500:]
    assert run.status == "done", f"{run.status}: {run.detail}\n{logs}"
    assert run.faults == [], run.faults
    nsteps = run.step_end_lengths_mm.shape[0]
    for s in range(3):
        assert run.step_status[s] == [0] * nsteps, f"strut {s} timed out a step: {run.step_status}"
        assert np.isfinite(run.step_times_s[s]).all(), run.step_times_s
    # lockstep: no strut reaches step k + 1 before every strut reached step k (STEP_ADVANCE)
    for k in range(nsteps - 1):
        assert min(run.step_times_s[s][k + 1] for s in range(3)) >= max(run.step_times_s[s][k] for s in range(3))
    assert run.delta[0] > 0.08, f"planner-frame change {run.delta} (dx, dy m, dtheta rad)"
    assert run.start_face != run.end_face, (run.start_face, run.end_face)
    # the trajectory is the robot's, recorded from the start: caps stay near the floor and finite
    assert np.isfinite(run.caps_m).all() and run.caps_m[..., 2].max() < 0.5
