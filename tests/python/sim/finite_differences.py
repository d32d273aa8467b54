"""Central differences at several step sizes, checked against each other before they judge a gradient.

A single central difference on a rollout is no reference: where contacts switch between sticking and
slipping the loss is rough, and differences at 1e-4, 1e-5 and 1e-6 relative can disagree with each
other, even in sign (docs/sim_validation.md, "Gradients"). A gradient is compared only where the three
agree, i.e. where the loss is smooth at the scale of the steps.
"""
from __future__ import annotations

from collections.abc import Callable

import torch

REL_STEPS = (1e-4, 1e-5, 1e-6)


def central_differences(loss: Callable[[torch.Tensor], torch.Tensor], value: float,
                        rel_steps: tuple[float, ...] = REL_STEPS) -> list[float]:
    """(loss(x + h) - loss(x - h)) / 2h at h = |value| * rel for each rel, float64, without autograd."""
    out = []
    with torch.no_grad():
        for rel in rel_steps:
            h = abs(value) * rel
            lp = loss(torch.tensor(value + h, dtype=torch.float64))
            lm = loss(torch.tensor(value - h, dtype=torch.float64))
            out.append(float((lp - lm) / (2 * h)))
    return out


def spread(values: list[float]) -> float:
    """Largest difference between the values relative to the largest magnitude (0 when all equal)."""
    top = max(abs(v) for v in values)
    return (max(values) - min(values)) / top if top else 0.0


def autograd_and_differences(loss: Callable[[torch.Tensor], torch.Tensor], value: float,
                             rel_steps: tuple[float, ...] = REL_STEPS) -> tuple[float, list[float]]:
    x = torch.tensor(value, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(loss(x), x)
    return float(g), central_differences(loss, value, rel_steps)
