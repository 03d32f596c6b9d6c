"""What every auxiliary representation objective receives and returns."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import torch
from torch import Tensor, nn


@dataclass
class MetricBatch:
    """One replay batch after the single encoder pass of ``MetricSAC.train``.

    :param z: online embeddings phi(s), with gradient into the encoder, (B, n)
    :param z_next: target-encoder embeddings phi_bar(s') without gradient, (B, n)
    :param z_target: target-encoder embeddings phi_bar(s) without gradient, only when the
        objective sets ``needs_target_embedding`` (else None)
    :param actions: (B, |A|), rewards and dones: (B, 1)
    :param gamma: discount of the metric's recursion
    """

    z: Tensor
    z_next: Tensor
    z_target: Optional[Tensor]
    actions: Tensor
    rewards: Tensor
    dones: Tensor
    gamma: float


class AuxiliaryObjective(nn.Module):
    """An auxiliary loss on the shared encoder, with the heads it learns.

    ``forward(batch)`` returns the weighted total loss (its gradient reaches the encoder through
    ``batch.z``) and a dict of detached scalars logged as ``train/<key>``.
    """

    # the objective reads phi_bar(s) (``batch.z_target``)
    needs_target_embedding: bool = False
    # ``distance(x, y)`` takes its second argument from the target encoder (MICo)
    distance_to_target: bool = False

    def distance(self, x: Tensor, y: Tensor) -> Tensor:
        """The learned distance d(x, y) between embeddings that the loss regresses (the second
        argument from the target encoder when ``distance_to_target``); None-objectives have none."""
        raise NotImplementedError(f"{type(self).__name__} learns no distance")

    def forward(self, batch: MetricBatch) -> tuple[Tensor, dict[str, Tensor]]:  # pragma: no cover - interface
        raise NotImplementedError


def random_pairs(batch_size: int, device: torch.device) -> Tensor:
    """Pair partner index j = perm(i) of a random permutation of the batch (paper Sec. 5.2)."""
    return torch.randperm(batch_size, device=device)
