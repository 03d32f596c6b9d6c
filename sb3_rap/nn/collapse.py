"""Does a batch of embeddings still spread in many directions? Pure functions on a (B, n) tensor.

A learned distance alone cannot tell: the RAP distance of Def. 5.4 with a small angle weight reads only
norms, so equal norms look like a collapse and a collapse onto one direction with varied norms does not.
These measures look at directions; the mean squared norm beside them shows the scale.
"""

from __future__ import annotations

import torch
from torch import Tensor


def effective_rank(z: Tensor) -> float:
    """Effective rank of the centred batch (Roy & Vetterli 2007): ``exp(H(p))`` with ``p`` the singular
    values of ``z - mean(z)`` normalised to sum 1. 1 for embeddings on one line, n for isotropic ones,
    0 for a batch of identical embeddings."""
    centred = z.double() - z.double().mean(0, keepdim=True)
    s = torch.linalg.svdvals(centred)
    total = s.sum()
    if total <= 1e-12 * max(1.0, float(z.double().abs().max())):
        return 0.0
    p = s / total
    p = p[p > 0]
    return float(torch.exp(-(p * p.log()).sum()))


def mean_pairwise_cosine(z: Tensor) -> float:
    """Mean cosine similarity over the distinct pairs of the batch (1: one direction for all)."""
    z = z.double()
    unit = z / torch.linalg.vector_norm(z, dim=1, keepdim=True).clamp_min(1e-12)
    gram = unit @ unit.T
    b = z.shape[0]
    return float((gram.sum() - gram.diagonal().sum()) / (b * (b - 1)))


def mean_dimension_std(z: Tensor) -> float:
    """Standard deviation of each embedding dimension over the batch, averaged over dimensions
    (0: every input gives the same embedding)."""
    return float(z.double().std(0, unbiased=False).mean())


def mean_squared_norm(z: Tensor) -> float:
    """``||z||^2`` averaged over the batch: a LayerNorm embedding with its initial gain and bias has n; a
    drift from it is a scale the critic reads as a moving input (docs/learning.md 1j, 1v)."""
    return float(z.double().pow(2).sum(1).mean())


def collapse_diagnostics(z: Tensor) -> dict[str, float]:
    """:param z: embeddings, (B, n) with B >= 2
    :return: ``effective_rank``, ``mean_cosine``, ``dimension_std`` and ``squared_norm`` of the batch"""
    if z.dim() != 2 or z.shape[0] < 2:
        raise ValueError(f"collapse diagnostics need a (B, n) batch with B >= 2, got shape {tuple(z.shape)}")
    return {
        "effective_rank": effective_rank(z),
        "mean_cosine": mean_pairwise_cosine(z),
        "dimension_std": mean_dimension_std(z),
        "squared_norm": mean_squared_norm(z),
    }
