"""Large batches are stepped in cache-sized chunks: the answer is the same as in one piece."""
import torch
from tensegrity_sim import physics
from tensegrity_sim.model import SimParams, State
from tensegrity_sim.terrain import Flat


def test_chunked_batch_with_per_robot_parameters_matches_one_piece(model, rest, monkeypatch):
    gen = torch.Generator().manual_seed(11)
    b = 150
    base = next(iter(rest.values())).repeat(b)
    s0 = State(base.pos, base.quat, base.vel + 0.2 * torch.randn(base.vel.shape, generator=gen, dtype=model.dtype),
               base.omega + 2.0 * torch.randn(base.omega.shape, generator=gen, dtype=model.dtype), base.rest)
    cmd = 0.6 * (2 * torch.rand(b, 6, generator=gen, dtype=model.dtype) - 1)
    params = SimParams.from_robot(model).replace(
        friction=0.6 + torch.rand(b, generator=gen, dtype=model.dtype),
        restitution=-0.1 - 0.3 * torch.rand(b, generator=gen, dtype=model.dtype))
    runs = {}
    for name, chunk_bytes in (("one piece", 10 ** 12), ("chunks of 64", 1)):
        monkeypatch.setattr(physics, "CHUNK_BYTES", chunk_bytes)
        s = s0
        for _ in range(15):
            s = physics.step(model, params, s, cmd, Flat(), 0.01)
        runs[name] = s
    a, c = runs["one piece"], runs["chunks of 64"]
    assert torch.allclose(a.pos, c.pos, atol=1e-9, rtol=0) and torch.allclose(a.vel, c.vel, atol=1e-7, rtol=0)
    assert torch.equal(a.rest, c.rest)
    assert float((a.pos - s0.pos).abs().max()) > 0.005  # they moved, each differently
    assert float(a.pos[:, 0, 0].std()) > 1e-4
