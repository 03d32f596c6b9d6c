"""MICo loss (RAP paper Eq. 7) against values computed by hand on a batch of two."""

from __future__ import annotations

import math

import pytest
import torch

from sb3_rap.objectives.base import MetricBatch
from sb3_rap.objectives.mico import MICoObjective

BETA, GAMMA = 0.1, 0.5
HALF_PI_BETA = BETA * math.pi / 2  # beta * theta for orthogonal vectors


def _batch(z: torch.Tensor, z_next: torch.Tensor | None = None) -> MetricBatch:
    return MetricBatch(
        z=z,
        z_next=torch.tensor([[1.0, 1.0], [-1.0, 1.0]]) if z_next is None else z_next,  # |.|^2 = 2, orthogonal
        z_target=torch.tensor([[2.0, 0.0], [0.0, 1.0]]),  # phi_bar(s): |.|^2 = 4 and 1
        actions=torch.zeros(2, 1),
        rewards=torch.tensor([[1.0], [0.5]]),
        dones=torch.zeros(2, 1),
        gamma=GAMMA,
    )


def _z() -> torch.Tensor:
    return torch.tensor([[1.0, 0.0], [0.0, 2.0]], requires_grad=True)  # phi(s): |.|^2 = 1 and 4


def test_mico_loss_by_hand():
    # Online U(z_i, zbar_j) = (|z_i|^2 + |zbar_j|^2) / 2 + beta * theta:
    #   U00 = (1 + 4) / 2 = 2.5 (parallel)   U01 = (1 + 1) / 2 + b = 1 + b
    #   U10 = (4 + 4) / 2 + b = 4 + b        U11 = (4 + 1) / 2 = 2.5 (parallel),  b = beta * pi / 2
    # Target T_ij = |r_i - r_j| + gamma * U(z'_i, z'_j), with U(z'_i, z'_i) = 2, U(z'_0, z'_1) = 2 + b:
    #   T00 = T11 = 0.5 * 2 = 1              T01 = T10 = 0.5 + 0.5 * (2 + b)
    b = HALF_PI_BETA
    t01 = 0.5 + GAMMA * (2 + b)
    diffs = [2.5 - 1.0, (1 + b) - t01, (4 + b) - t01, 2.5 - 1.0]
    huber = [0.5 * d * d if abs(d) < 1 else abs(d) - 0.5 for d in diffs]
    expected = sum(huber) / 4  # all B x B = 4 pairs
    # written out: diffs 1.5, -0.42146, 2.57854, 1.5 -> Huber 1, 0.08882, 2.07854, 1 -> mean 1.04184
    assert expected == pytest.approx(1.04184, abs=1e-5)

    objective = MICoObjective(mico_weight=0.25, beta=BETA)
    total, logs = objective(_batch(_z()))
    assert logs["mico_loss"].item() == pytest.approx(expected, abs=1e-5)
    assert total.item() == pytest.approx(0.25 * expected, abs=1e-5)
    online_mean = (2.5 + 1 + b + 4 + b + 2.5) / 4
    assert logs["embedding_distance"].item() == pytest.approx(online_mean, abs=1e-5)


def test_mico_target_is_stop_gradient_and_online_trains_phi():
    z = _z()
    z_next = torch.tensor([[1.0, 1.0], [-1.0, 1.0]], requires_grad=True)
    total, _ = MICoObjective(beta=BETA)(_batch(z, z_next))
    total.backward()
    assert z_next.grad is None
    assert z.grad is not None and torch.count_nonzero(z.grad) > 0


def test_mico_uses_target_embedding():
    assert MICoObjective.needs_target_embedding
    batch = _batch(_z())
    batch.z_target = batch.z_target + 1.0  # the online distance reads phi_bar(s)
    _, moved = MICoObjective(beta=BETA)(batch)
    _, logs = MICoObjective(beta=BETA)(_batch(_z()))
    assert moved["embedding_distance"].item() != pytest.approx(logs["embedding_distance"].item())
