"""The speed-ups in physics.py and quat.py compute the same numbers as the general code paths."""
import torch
from tensegrity_sim.physics import step
from tensegrity_sim.quat import quat_mul
from tensegrity_sim.terrain import Flat, Incline


def test_flat_ground_fast_path_matches_the_general_terrain_path(model, params, rest):
    """Flat() skips the terrain query and tangent-frame construction; a 0-degree Incline takes the
    general path. Robots thrown at the floor with random motor commands must move identically."""
    gen = torch.Generator().manual_seed(3)
    s = next(iter(rest.values())).repeat(8)
    s = type(s)(s.pos, s.quat, s.vel + 0.3 * torch.randn(s.vel.shape, generator=gen, dtype=s.vel.dtype),
                s.omega + 3.0 * torch.randn(s.omega.shape, generator=gen, dtype=s.omega.dtype), s.rest)
    cmd = 2 * torch.rand(8, 6, generator=gen, dtype=s.pos.dtype) - 1
    a = b = s
    for _ in range(60):
        a = step(model, params, a, cmd, Flat(), 0.01)
        b = step(model, params, b, cmd, Incline(0.0), 0.01)
    assert float((a.pos - s.pos).abs().max()) > 0.01  # they did move
    assert torch.allclose(a.pos, b.pos, atol=1e-9, rtol=0) and torch.allclose(a.vel, b.vel, atol=1e-7, rtol=0)


def test_quaternion_product_is_the_hamilton_product():
    gen = torch.Generator().manual_seed(0)
    q, r = torch.randn(2, 50, 4, generator=gen, dtype=torch.float64)
    w1, x1, y1, z1 = q.unbind(-1)
    w2, x2, y2, z2 = r.unbind(-1)
    textbook = torch.stack((w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2), dim=-1)
    assert torch.equal(quat_mul(q, r), textbook)
    assert torch.equal(quat_mul(q[:1], r), quat_mul(q[:1].expand(50, 4), r))  # broadcasting
    i, j = torch.tensor([0.0, 1, 0, 0]), torch.tensor([0.0, 0, 1, 0])
    assert torch.equal(quat_mul(i, j), torch.tensor([0.0, 0, 0, 1]))  # i j = k
    assert torch.equal(quat_mul(j, i), torch.tensor([0.0, 0, 0, -1]))  # j i = -k
