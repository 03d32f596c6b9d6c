"""DBC losses (Zhang et al. 2021, Eq. 4, dynamics NLL, reward decoder) against values computed by hand."""

from __future__ import annotations

import math

import pytest
import torch
from torch import nn

from sb3_rap.objectives import dbc
from sb3_rap.objectives.base import MetricBatch
from sb3_rap.objectives.dbc import DBCObjective

GAMMA = 0.2


class FixedDynamics(nn.Module):
    """Predicts the same Gaussians whatever the input:
    mu_0 = (0, 0), mu_1 = (3, 0), sigma_0 = (1, 1), sigma_1 = (1, 5)."""

    def __init__(self) -> None:
        super().__init__()
        self.mu = nn.Parameter(torch.tensor([[0.0, 0.0], [3.0, 0.0]]))
        self.sigma = nn.Parameter(torch.tensor([[1.0, 1.0], [1.0, 5.0]]))

    def forward(self, z, actions):
        return self.mu * 1.0, self.sigma * 1.0


class ConstantDecoder(nn.Module):
    """Predicts reward 2 and records its input."""

    def forward(self, x):
        self.seen = x.detach().clone()
        return torch.full((x.shape[0], 1), 2.0)


def _objective(**kwargs) -> DBCObjective:
    objective = DBCObjective(2, 1, **kwargs)
    objective.dynamics_head = FixedDynamics()
    objective.reward_decoder = ConstantDecoder()
    return objective


def _batch(z: torch.Tensor) -> MetricBatch:
    return MetricBatch(
        z=z,
        z_next=torch.tensor([[1.0, 0.0], [3.0, 5.0]]),
        z_target=None,
        actions=torch.zeros(2, 1),
        rewards=torch.tensor([[1.0], [0.5]]),
        dones=torch.zeros(2, 1),
        gamma=GAMMA,
    )


@pytest.fixture
def swap_pairs(monkeypatch):
    """Pair 0 with 1 and 1 with 0 (the permutation [1, 0])."""
    monkeypatch.setattr(dbc, "random_pairs", lambda n, device: torch.tensor([1, 0]))


def test_dbc_losses_by_hand(swap_pairs):
    z = torch.tensor([[1.0, 2.0], [0.0, 4.0]], requires_grad=True)
    objective = _objective(bisim_coef=0.5, dynamics_coef=0.1, reward_coef=0.01, per_dimension=False)
    total, logs = objective(_batch(z))
    # bisim: ||z_0 - z_1||_1 = 1 + 2 = 3 for both pairs;
    # W2 = sqrt(|mu_0 - mu_1|^2 + |sigma_0 - sigma_1|^2) = sqrt(3^2 + 4^2) = 5;
    # target = |1 - 0.5| + 0.2 * 5 = 1.5; loss = (3 - 1.5)^2 = 2.25
    assert logs["bisim_loss"].item() == pytest.approx(2.25, abs=1e-6)
    assert logs["embedding_distance"].item() == pytest.approx(3.0)
    # dynamics NLL, mean over 4 entries of 0.5 ((x - mu) / sigma)^2 + log sigma:
    #   (0.5 + 0 + 0 + (0.5 + log 5)) / 4
    dynamics = (1.0 + math.log(5.0)) / 4
    assert logs["dynamics_loss"].item() == pytest.approx(dynamics, abs=1e-6)
    # reward decoder predicts 2: ((2 - 1)^2 + (2 - 0.5)^2) / 2 = 1.625
    assert logs["reward_loss"].item() == pytest.approx(1.625, abs=1e-6)
    assert total.item() == pytest.approx(0.5 * 2.25 + 0.1 * dynamics + 0.01 * 1.625, abs=1e-6)


def test_dbc_per_dimension_loss_by_hand(swap_pairs):
    """The released code's form (default): each dimension regressed on its own."""
    z = torch.tensor([[1.0, 2.0], [0.0, 4.0]], requires_grad=True)
    objective = _objective(bisim_coef=1.0, dynamics_coef=0.0, reward_coef=0.0)
    total, logs = objective(_batch(z))
    # smooth-L1 per dimension of z_0 - z_1 = (1, -2): (|1| - 0.5, |2| - 0.5) = (0.5, 1.5)
    # per-dimension W2: (sqrt(3^2 + 0^2), sqrt(0^2 + 4^2)) = (3, 4)
    # targets: |1 - 0.5| + 0.2 * (3, 4) = (1.1, 1.3); loss = ((0.5 - 1.1)^2 + (1.5 - 1.3)^2) / 2 = 0.2
    assert logs["bisim_loss"].item() == pytest.approx(0.2, abs=1e-6)
    assert total.item() == pytest.approx(0.2, abs=1e-6)
    assert logs["embedding_distance"].item() == pytest.approx(1.0)  # mean of (0.5, 1.5)
    total.backward()
    # d loss / d z_0 per dimension: (2 * (0.5 - 1.1) * 1, 2 * (1.5 - 1.3) * -1) / 2 per pair, two pairs alike
    torch.testing.assert_close(z.grad, torch.tensor([[-0.6 - 0.6, -0.2 - 0.2], [1.2, 0.4]]) / 2)


def test_dbc_reward_decoder_reads_a_sample_of_the_predicted_next_embedding(swap_pairs):
    objective = _objective()
    torch.manual_seed(3)
    objective(_batch(torch.zeros(2, 2, requires_grad=True)))
    torch.manual_seed(3)
    eps = torch.randn(2, 2)
    expected = objective.dynamics_head.mu.detach() + objective.dynamics_head.sigma.detach() * eps
    torch.testing.assert_close(objective.reward_decoder.seen, expected)


def test_dbc_bisim_target_is_stop_gradient(swap_pairs):
    # With only the bisimulation loss, the dynamics model (inside the target) gets no gradient.
    z = torch.tensor([[1.0, 2.0], [0.0, 4.0]], requires_grad=True)
    objective = _objective(dynamics_coef=0.0, reward_coef=0.0, per_dimension=False)
    total, _ = objective(_batch(z))
    total.backward()
    mu_grad = objective.dynamics_head.mu.grad
    assert mu_grad is None or torch.count_nonzero(mu_grad) == 0
    # total = 0.5 * mean_i (d_i - 1.5)^2 with d_i = ||z_i - z_j(i)||_1 = 3:
    # dtotal/dd_i = 0.5 * (3 - 1.5) = 0.75;
    # dd_0/dz_0 = dd_1/dz_0 = sign(z_0 - z_1) = (+1, -1), and the opposite for z_1 -> z_0.grad = (1.5, -1.5)
    torch.testing.assert_close(z.grad, torch.tensor([[1.5, -1.5], [-1.5, 1.5]]))


def test_dbc_trains_encoder_dynamics_and_decoder():
    torch.manual_seed(0)
    objective = DBCObjective(4, 2, hidden=8)
    z = torch.randn(6, 4, requires_grad=True)
    rewards, dones = torch.randn(6, 1), torch.zeros(6, 1)
    batch = MetricBatch(z, torch.randn(6, 4), None, torch.randn(6, 2), rewards, dones, 0.99)
    total, logs = objective(batch)
    total.backward()
    assert set(logs) == {"bisim_loss", "dynamics_loss", "reward_loss", "embedding_distance"}
    assert torch.count_nonzero(z.grad) > 0
    for name, p in objective.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all(), name
