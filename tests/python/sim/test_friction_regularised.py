"""contact.FRICTION_MODEL "regularised" (off by default): f_t = -mu f_n v_t / sqrt(|v_t|^2 + v_eps^2) solved
implicitly for the post-step slip (friction_regularised.py), an experiment of issue 17's convergence study
(docs/sim_validation.md). The torch step only: the fused kernel, which has the Coulomb cone, must refuse it.
"""
import pytest
import torch
from tensegrity_sim import contact, fused
from tensegrity_sim.friction_regularised import regularised_impulses
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.rest import start_state
from tensegrity_sim.robot import load_robot
from tensegrity_sim.terrain import Flat

V_EPS = 0.005


@pytest.fixture
def law():
    kept = contact.FRICTION_MODEL, contact.FRICTION_VEPS_MPS
    yield
    contact.FRICTION_MODEL, contact.FRICTION_VEPS_MPS = kept


def _coupled(b: int = 64, k: int = 3, seed: int = 0):
    """b cases of k live contacts on one rigid body (a rank-6 Delassus matrix, plus a little compliance),
    all approaching and slipping at random: strongly coupled contacts, as three caps of a face are."""
    g = torch.Generator().manual_seed(seed)
    jac = torch.randn(b, 3 * k, 6, generator=g, dtype=torch.float64) * 0.5
    d = jac @ jac.mT / 0.72 + 0.05 * torch.eye(3 * k, dtype=torch.float64)
    vc = torch.randn(b, k, 3, generator=g, dtype=torch.float64) * 0.05
    vc[..., 0] = -9.81 * 0.0025 - 0.01 * torch.rand(b, k, generator=g, dtype=torch.float64)
    gap = -1e-3 * torch.rand(b, k, generator=g, dtype=torch.float64)
    b_n = 0.2 * (-gap) / 0.0025 - vc[..., 0]
    return d, vc, gap, b_n


def _law_error(d, vc, lam, mu):
    """Per contact |lambda_t - (-mu lambda_n v_t+ / sqrt(|v_t+|^2 + v_eps^2))| / (mu lambda_n), and lambda_n."""
    b, k = vc.shape[:2]
    lam3 = lam.view(b, k, 3)
    vt = (vc + (d @ lam.unsqueeze(-1)).view(b, k, 3))[..., 1:]
    ln = lam3[..., 0]
    want = -mu * ln.unsqueeze(-1) * vt / torch.sqrt((vt * vt).sum(-1, keepdim=True) + V_EPS ** 2)
    return (lam3[..., 1:] - want).norm(dim=-1) / (mu * ln + 1e-30), ln


def test_the_law_holds_at_the_solution_of_coupled_contacts():
    d, vc, gap, b_n = _coupled()
    mu = 0.5
    lam = regularised_impulses(d, vc, gap, torch.full((64, 1), mu, dtype=torch.float64), b_n,
                               torch.zeros_like(gap), 1e-4 * d.diagonal(dim1=1, dim2=2).mean(-1), V_EPS, 2)
    err, ln = _law_error(d, vc, lam, mu)
    loaded = ln > 1e-3
    assert int(loaded.sum()) > 100
    assert float(err[loaded].median()) < 1e-5     # the regularisation (1e-4 of D) sets this floor
    assert float(err[loaded].max()) < 0.02
    assert bool((lam.view(64, 3, 3)[..., 0] >= 0).all())   # contacts only push


def test_sliding_and_holding_one_contact():
    """One contact, effective mass 1 kg: a fast slip keeps sliding under about mu lambda_n; a slip that
    friction can stop ends slower than v_eps."""
    d = torch.eye(3, dtype=torch.float64).unsqueeze(0)
    gap = torch.full((1, 1), -1e-4, dtype=torch.float64)
    mu = torch.full((1, 1), 0.5, dtype=torch.float64)
    for slip, sliding in ((1.0, True), (0.005, False)):
        vc = torch.tensor([[[-0.1, slip, 0.0]]], dtype=torch.float64)
        lam = regularised_impulses(d, vc, gap, mu, -vc[..., 0], torch.zeros(1, 1, dtype=torch.float64),
                                   torch.zeros(1, dtype=torch.float64), V_EPS, 2).view(3)
        assert float(lam[0]) == pytest.approx(0.1)               # stops the approach
        after = slip + float(lam[1])
        if sliding:
            assert float(lam[1]) == pytest.approx(-0.05, rel=1e-4)  # mu lambda_n: v_eps / slip off the cone
            assert after == pytest.approx(0.95, rel=1e-4)
        else:
            assert 0 < after < V_EPS / 2 and float(lam[1]) > -0.05


def test_bad_settings_are_refused(law):
    d, vc, gap, _ = _coupled(b=1, k=2)
    one = lambda v: torch.tensor([[v]], dtype=torch.float64)  # noqa: E731
    args = (d, vc, gap, one(0.5), one(-0.24), one(0.336), one(0.985), 0.0025, 3, d.diagonal(dim1=1, dim2=2).mean(-1))
    contact.FRICTION_MODEL = "viscous"
    with pytest.raises(ValueError, match="FRICTION_MODEL"):
        contact.solve_impulses(d.clone(), *args[1:])
    contact.FRICTION_MODEL, contact.FRICTION_VEPS_MPS = "regularised", 0.0
    with pytest.raises(ValueError, match="FRICTION_VEPS_MPS"):
        contact.solve_impulses(d.clone(), *args[1:])


def test_the_fused_kernel_refuses_the_regularised_law(law):
    assert contact.FRICTION_MODEL == "coulomb"      # the default stays the cone
    model = RobotModel.build(load_robot())
    params = SimParams.from_robot(model)
    state = start_state(model)
    cmd = torch.zeros(1, 6, dtype=torch.float64)
    assert fused.usable(model, params, state, cmd, Flat()) == fused.available()[0]
    contact.FRICTION_MODEL = "regularised"
    assert not fused.usable(model, params, state, cmd, Flat())


def test_the_impulses_are_differentiable():
    """sysid would fit mu through the law: autograd against central differences in mu and the slip of two
    coupled contacts (the bisection carries no gradient; its two Newton steps and the Newton solve do)."""
    g = torch.Generator().manual_seed(3)
    jac = torch.randn(1, 6, 6, generator=g, dtype=torch.float64) * 0.5
    d = jac @ jac.mT / 0.72 + 0.05 * torch.eye(6, dtype=torch.float64)
    vn = torch.full((1, 2, 1), -0.03, dtype=torch.float64)
    gap = torch.full((1, 2), -5e-4, dtype=torch.float64)
    reg = 1e-4 * d.diagonal(dim1=1, dim2=2).mean(-1)

    def impulses(mu, slip):
        vc = torch.cat((vn, slip), dim=-1)
        return regularised_impulses(d, vc, gap, mu, 0.04 - vc[..., 0], torch.zeros_like(gap), reg, V_EPS, 2)

    mu = torch.full((1, 1), 0.5, dtype=torch.float64, requires_grad=True)
    slip = (torch.randn(1, 2, 2, generator=g, dtype=torch.float64) * 0.02).requires_grad_(True)
    lam = impulses(mu, slip).detach().view(2, 3)
    assert bool((lam[:, 0] > 0).all()) and float(lam[:, 1:].abs().max()) > 1e-3   # both push, with friction
    assert torch.autograd.gradcheck(impulses, (mu, slip), eps=1e-7, atol=1e-5, rtol=1e-3)
