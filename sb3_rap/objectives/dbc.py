"""The DBC objective (Zhang et al. 2021, "Learning Invariant Representations for RL without
Reconstruction"): bisimulation loss with a learned Gaussian dynamics model and a reward decoder."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from sb3_rap.nn.distances import gaussian_w2
from sb3_rap.nn.heads import HIDDEN, SIGMA_BOUNDS, DynamicsHead
from sb3_rap.nn.losses import gaussian_nll
from sb3_rap.objectives.base import AuxiliaryObjective, DiagnosticBatch, MetricBatch, random_pairs


class DBCObjective(AuxiliaryObjective):
    """``bisim_coef * L_bisim + dynamics_coef * L_P + reward_coef * L_R`` on one batch.

    - L_bisim (DBC Eq. 4) over pairs (i, perm(i)) of a random permutation:
      ``(||z_i - z_j||_1 - |r_i - r_j| - gamma * W2(P(z_i, a_i), P(z_j, a_j)))^2``, the target
      (reward term and W2 between the predicted diagonal Gaussians) without gradient.
    - L_P: Gaussian NLL of the stop-gradient next embedding phi_bar(s') under P(phi(s), a).
    - L_R: squared error of the reward decoder R(z'_hat) at a sample z'_hat = mu + sigma * eps of
      the predicted next embedding, as DBC's released code does.

    ``per_dimension=True`` (default, DBC's released code): each dimension k is regressed on its own,
    ``smoothL1(z_ik - z_jk)`` against ``|r_i - r_j| + gamma * W2_k``, the squared error averaged over
    pairs and dimensions; the distance is the mean over dimensions of the smooth-L1 differences.
    ``per_dimension=False`` is the paper's Eq. 4 with full-vector norms, which sets an L1 norm (~n
    times a coordinate's difference) equal to an L2-based W2 (~sqrt(n) times): the only way to
    satisfy it is to shrink the differences onto few dimensions, and on Pendulum it collapsed the
    embedding and broke SAC (docs/learning.md).
    Like the sources, the recursion is not cut at terminal transitions.

    :param features_dim: embedding size n
    :param action_dim: action size |A|
    :param bisim_coef: weight of the bisimulation loss
    :param dynamics_coef: weight of the dynamics-model NLL
    :param reward_coef: weight of the reward-decoder loss
    :param hidden: width of the dynamics model and reward decoder
    :param dynamics_sigma_bounds: (min, max) of the dynamics-model std
    :param per_dimension: the released code's per-dimension regression (True) or Eq. 4's full vectors
    """

    learns_distance = True

    def __init__(
        self,
        features_dim: int,
        action_dim: int,
        bisim_coef: float = 0.5,
        dynamics_coef: float = 1.0,
        reward_coef: float = 1.0,
        hidden: int = HIDDEN,
        dynamics_sigma_bounds: tuple[float, float] = SIGMA_BOUNDS,
        per_dimension: bool = True,
    ) -> None:
        super().__init__()
        self.bisim_coef = bisim_coef
        self.dynamics_coef = dynamics_coef
        self.reward_coef = reward_coef
        self.per_dimension = per_dimension
        self.dynamics_head = DynamicsHead(features_dim, action_dim, hidden, dynamics_sigma_bounds)
        # DBC's reward decoder: Linear -> LayerNorm -> ReLU -> Linear, a point prediction
        self.reward_decoder = nn.Sequential(
            nn.Linear(features_dim, hidden), nn.LayerNorm(hidden), nn.ReLU(), nn.Linear(hidden, 1)
        )

    def distance(self, x: Tensor, y: Tensor) -> Tensor:
        if self.per_dimension:  # the released code's: smooth-L1 per dimension, averaged
            return F.smooth_l1_loss(x.float(), y.float(), reduction="none").mean(-1)
        return (x.float() - y.float()).abs().sum(-1)  # Eq. 4's L1 distance

    def diagnostics(self, batch: DiagnosticBatch) -> dict[str, float]:
        """The learned distance's (see the base class) and the dynamics model's squared error against
        phi_bar(s')."""
        mu_next = self.dynamics_head(batch.z, batch.actions)[0]
        return {**super().diagnostics(batch), "dynamics_mse": float((mu_next - batch.z_next).pow(2).mean())}

    def forward(self, batch: MetricBatch) -> tuple[Tensor, dict[str, Tensor]]:
        z = batch.z
        mu_p, sigma_p = self.dynamics_head(z, batch.actions)
        dynamics_loss = gaussian_nll(batch.z_next.detach(), mu_p, sigma_p)
        z_next_sample = mu_p + sigma_p * torch.randn_like(sigma_p)
        reward_loss = F.mse_loss(self.reward_decoder(z_next_sample).float(), batch.rewards.float())

        j = random_pairs(z.shape[0], z.device)
        r = batch.rewards.float().reshape(-1)
        mu, sigma = mu_p.detach(), sigma_p.detach()
        if self.per_dimension:
            # per dimension k: smoothL1(z_ik - z_jk) against |r_i - r_j| + gamma * W2_k (target without gradient)
            z_dist = F.smooth_l1_loss(z.float(), z[j].float(), reduction="none")
            w2 = (mu - mu[j]).pow(2) + (sigma - sigma[j]).pow(2)
            target = (r - r[j]).abs()[:, None] + batch.gamma * w2.sqrt()
        else:
            # DBC Eq. 4: ||z_i - z_j||_1 against |r_i - r_j| + gamma * W2, the target without gradient
            z_dist = self.distance(z, z[j])
            target = (r - r[j]).abs() + batch.gamma * gaussian_w2(mu, sigma, mu[j], sigma[j])
        bisim_loss = (z_dist - target).pow(2).mean()

        total = (
            self.bisim_coef * bisim_loss + self.dynamics_coef * dynamics_loss + self.reward_coef * reward_loss
        )
        logs = {
            "bisim_loss": bisim_loss.detach(),
            "dynamics_loss": dynamics_loss.detach(),
            "reward_loss": reward_loss.detach(),
            "embedding_distance": self.distance(z.detach(), z[j].detach()).mean(),
        }
        return total, logs
