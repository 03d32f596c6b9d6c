"""The MICo objective (Castro et al. 2021) in its sampled form, Eq. 7 of the RAP paper."""

from __future__ import annotations

import torch.nn.functional as F
from torch import Tensor

from sb3_rap.nn.distances import mico_distance
from sb3_rap.objectives.base import AuxiliaryObjective, MetricBatch


class MICoObjective(AuxiliaryObjective):
    """``mico_weight * L_MICo`` over all B x B pairs of the batch (as MICo does).

    For every pair (i, j) (i = j included):

    - online distance ``U(phi(s_i), phi_bar(s_j))``, the second argument from the target encoder;
    - target ``|r_i - r_j| + gamma * U(phi_bar(s'_i), phi_bar(s'_j))``, no gradient (the
      "shift MICo" target of Eq. 7: the reward difference is sampled, not of expectations);
    - Huber loss (smooth L1, delta 1) between the two, averaged over the B^2 pairs.

    ``U(x, y) = (||x||^2 + ||y||^2) / 2 + beta * theta(x, y)`` (MICo Sec. 5). Like the sources,
    the recursion is not cut at terminal transitions.

    :param mico_weight: weight of the MICo loss added to the critic loss
    :param beta: weight of the angle theta in U
    """

    needs_target_embedding = True
    learns_distance = True
    distance_to_target = True

    def __init__(self, mico_weight: float = 0.5, beta: float = 0.1) -> None:
        super().__init__()
        self.mico_weight = mico_weight
        self.beta = beta

    def distance(self, x: Tensor, y: Tensor) -> Tensor:
        return mico_distance(x, y, self.beta)  # MICo's U, y from the target encoder

    def forward(self, batch: MetricBatch) -> tuple[Tensor, dict[str, Tensor]]:
        assert batch.z_target is not None, "MICo needs phi_bar(s): needs_target_embedding is set"
        # (B, 1, n) against (1, B, n): U of every pair (i, j)
        online = self.distance(batch.z[:, None], batch.z_target[None])
        r = batch.rewards.float().reshape(-1)
        z_next = batch.z_next.detach()
        # RAP paper Eq. 7: target |r_i - r_j| + gamma * U(phi_bar(s'_i), phi_bar(s'_j)), stop-gradient
        next_distance = self.distance(z_next[:, None], z_next[None])
        target = (r[:, None] - r[None]).abs() + batch.gamma * next_distance
        loss = F.smooth_l1_loss(online, target.detach())
        logs = {"mico_loss": loss.detach(), "embedding_distance": online.detach().mean()}
        return self.mico_weight * loss, logs
