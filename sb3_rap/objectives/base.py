"""What every auxiliary representation objective receives and returns."""

from __future__ import annotations

from dataclasses import dataclass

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
    z_target: Tensor | None
    actions: Tensor
    rewards: Tensor
    dones: Tensor
    gamma: float


@dataclass
class DiagnosticBatch:
    """One replay batch embedded for diagnostics (no gradient anywhere).

    :param z: online embeddings phi(s), (B, n)
    :param z_target: target-encoder embeddings phi_bar(s), (B, n)
    :param z_next: target-encoder embeddings phi_bar(s'), (B, n)
    :param actions: (B, |A|)
    :param values: the critic's soft values V(s), (B,)
    :param pairs: partner index j of each i, (B,)
    """

    z: Tensor
    z_target: Tensor
    z_next: Tensor
    actions: Tensor
    values: Tensor
    pairs: Tensor


def bound_violation_rate(value_gaps: Tensor, distances: Tensor) -> float:
    """:param value_gaps: ``|V(s_i) - V(s_j)|`` per pair
    :param distances: ``d(s_i, s_j)`` per pair
    :return: the fraction of pairs whose value gap exceeds their distance"""
    return float((value_gaps > distances).float().mean())


class AuxiliaryObjective(nn.Module):
    """An auxiliary loss on the shared encoder, with the heads it learns.

    ``forward(batch)`` returns the weighted total loss (its gradient reaches the encoder through
    ``batch.z``) and a dict of detached scalars logged as ``train/<key>``; ``diagnostics(batch)``
    returns what it learned, logged as ``diagnostics/<key>``.
    """

    # the objective reads phi_bar(s) (``batch.z_target``)
    needs_target_embedding: bool = False
    # the objective defines ``distance(x, y)``, the metric it learns
    learns_distance: bool = False
    # ``distance(x, y)`` takes its second argument from the target encoder (MICo)
    distance_to_target: bool = False

    def distance(self, x: Tensor, y: Tensor) -> Tensor:
        """The learned distance d(x, y) between embeddings that the loss regresses (the second
        argument from the target encoder when ``distance_to_target``); None-objectives have none."""
        raise NotImplementedError(f"{type(self).__name__} learns no distance")

    def forward(self, batch: MetricBatch) -> tuple[Tensor, dict[str, Tensor]]:  # pragma: no cover - interface
        raise NotImplementedError

    def diagnostics(self, batch: DiagnosticBatch) -> dict[str, float]:
        """The learned distance over the pairs (i, j) and how often the value bound
        ``|V(s_i) - V(s_j)| <= d(s_i, s_j)`` (paper Thm 5.3) fails for the critic's values; an objective
        with heads adds theirs. Empty without a learned distance."""
        if not self.learns_distance:
            return {}
        j = batch.pairs
        d = self.distance(batch.z, (batch.z_target if self.distance_to_target else batch.z)[j]).float()
        gaps = (batch.values - batch.values[j]).abs()
        return {
            "distance_mean": float(d.mean()),
            "distance_std": float(d.std()),
            "distance_min": float(d.min()),
            "distance_max": float(d.max()),
            "value_gap_mean": float(gaps.mean()),
            "bound_violation_rate": bound_violation_rate(gaps, d),
        }


def random_pairs(batch_size: int, device: torch.device) -> Tensor:
    """Pair partner index j = perm(i) of a random permutation of the batch (paper Sec. 5.2)."""
    return torch.randperm(batch_size, device=device)
