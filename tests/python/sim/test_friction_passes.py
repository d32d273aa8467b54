"""contact.FRICTION_PASSES (off by default): kinetic friction turned against the slip the impulses leave.

The active-set passes give a sliding contact kinetic friction against its contact-free slip; the other
contacts' impulses can turn that slip, and then friction pushes the contact along its own slip. The
friction passes iterate the direction to the slip after the impulses (maximal dissipation). An
experiment of issue 17's convergence study (docs/sim_validation.md): it does not make the gaits
converge, so it stays off, and the fused kernel, which does not have it, must refuse it.
"""
import pytest
import torch
from tensegrity_sim import contact, fused
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.rest import start_state
from tensegrity_sim.robot import load_robot
from tensegrity_sim.terrain import Flat


@pytest.fixture
def passes():
    kept = contact.FRICTION_PASSES
    yield
    contact.FRICTION_PASSES = kept


def _case(seed: int):
    """Two live contacts coupled through a random Delassus matrix, both approaching, slipping at random."""
    g = torch.Generator().manual_seed(seed)
    a = torch.randn(1, 6, 6, generator=g, dtype=torch.float64)
    d = a @ a.mT + 0.5 * torch.eye(6, dtype=torch.float64)
    vc = torch.randn(1, 2, 3, generator=g, dtype=torch.float64)
    vc[..., 0] = -vc[..., 0].abs() - 0.5
    return d, vc, torch.full((1, 2), -1e-3, dtype=torch.float64)


def _friction_along_slip(friction_passes: int) -> list[float]:
    """cos(friction impulse, slip after the impulses) of every sliding contact over a dozen cases."""
    contact.FRICTION_PASSES = friction_passes
    one = lambda v: torch.tensor([[v]], dtype=torch.float64)  # noqa: E731
    cosines = []
    for seed in range(12):
        d, vc, gap = _case(seed)
        lam = contact.solve_impulses(d.clone(), vc, gap, one(0.5), one(-0.24), one(0.336), one(0.985), 0.0025, 3,
                                     d.diagonal(dim1=1, dim2=2).mean(-1))
        after = vc + (d @ lam.unsqueeze(-1)).view(1, 2, 3)
        for c in range(2):
            lt, vt = lam.view(2, 3)[c, 1:], after[0, c, 1:]
            if vt.norm() > 1e-6 and lt.norm() > 0:
                cosines.append(float(lt @ vt / (lt.norm() * vt.norm())))
    return cosines


def test_friction_passes_keep_kinetic_friction_against_the_slip(passes):
    before = _friction_along_slip(0)
    assert max(before) > 0.5          # without them friction can push a contact along its slip
    after = _friction_along_slip(8)
    assert len(after) >= 12
    assert max(after) < 0.0           # with them it never does ...
    assert sorted(after)[len(after) // 2] < -0.999   # ... and mostly opposes it exactly


def test_the_fused_kernel_refuses_the_friction_passes(passes):
    model = RobotModel.build(load_robot())
    params = SimParams.from_robot(model)
    state = start_state(model)
    cmd = torch.zeros(1, 6, dtype=torch.float64)
    contact.FRICTION_PASSES = 0
    ok = fused.available()[0]
    assert fused.usable(model, params, state, cmd, Flat()) == ok
    contact.FRICTION_PASSES = 4
    assert not fused.usable(model, params, state, cmd, Flat())
