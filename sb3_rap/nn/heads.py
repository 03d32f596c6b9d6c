"""Gaussian heads: the learned reward r_psi(z) and dynamics P_eta(z, a) of paper Sec. 5.2 / App. B.1.2."""

from __future__ import annotations

import torch
from torch import Tensor, nn

# The heads' defaults: App. B.3's hidden width, and the (min, max) of the predicted std.
HIDDEN = 512
SIGMA_BOUNDS = (1e-4, 10.0)


class GaussianHead(nn.Module):
    """Two-layer MLP (App. B.3: 512 hidden, ReLU) giving a diagonal Gaussian (mean, std).

    The std is ``sigma_min + (sigma_max - sigma_min) * sigmoid(.)``, so it stays in
    ``(sigma_min, sigma_max)`` and the NLL cannot diverge.

    :param in_dim: input size (embedding, or embedding + action for the dynamics head)
    :param out_dim: size of the predicted variable (1 for the reward, n for the next embedding)
    :param hidden: hidden width
    :param sigma_bounds: (sigma_min, sigma_max)
    """

    def __init__(
        self,
        in_dim: int,
        out_dim: int,
        hidden: int = HIDDEN,
        sigma_bounds: tuple[float, float] = SIGMA_BOUNDS,
    ):
        super().__init__()
        if not 0 < sigma_bounds[0] < sigma_bounds[1]:
            raise ValueError(f"sigma_bounds must satisfy 0 < min < max, got {sigma_bounds}")
        self.sigma_min, self.sigma_max = float(sigma_bounds[0]), float(sigma_bounds[1])
        self.net = nn.Sequential(nn.Linear(in_dim, hidden), nn.ReLU(), nn.Linear(hidden, 2 * out_dim))

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        mu, pre_sigma = self.net(x).float().chunk(2, dim=-1)
        sigma = self.sigma_min + (self.sigma_max - self.sigma_min) * torch.sigmoid(pre_sigma)
        return mu, sigma


class RewardHead(GaussianHead):
    """r_psi(z) = (mu_r, sigma_r): Gaussian over the (action-repeat summed) reward given the embedding."""

    def __init__(
        self, features_dim: int, hidden: int = HIDDEN, sigma_bounds: tuple[float, float] = SIGMA_BOUNDS
    ):
        super().__init__(features_dim, 1, hidden, sigma_bounds)


class DynamicsHead(GaussianHead):
    """P_eta(z, a) = (mu_P, sigma_P): diagonal Gaussian over the next embedding.

    :param features_dim: embedding size n
    :param action_dim: action size |A|
    :param hidden: hidden width
    :param sigma_bounds: (sigma_min, sigma_max)
    :param residual: predict the change of the embedding, ``mu_P = z + MLP(z, a)``, so that the
        untrained model says "no change" instead of "0"
    """

    def __init__(
        self,
        features_dim: int,
        action_dim: int,
        hidden: int = HIDDEN,
        sigma_bounds: tuple[float, float] = SIGMA_BOUNDS,
        residual: bool = False,
    ):
        super().__init__(features_dim + action_dim, features_dim, hidden, sigma_bounds)
        self.residual = residual

    def forward(self, z: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:  # type: ignore[override]
        mu, sigma = super().forward(torch.cat([z, actions.to(z.dtype)], dim=-1))
        return (z.float() + mu if self.residual else mu), sigma
