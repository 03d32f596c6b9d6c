"""Distances on embedding vectors (pure functions, batched over the leading dimension)."""

from __future__ import annotations

import torch
from torch import Tensor

# Floor of the cosine's denominator, so that a zero vector gives cos = 0.
COS_EPS = 1e-12


def angle(x: Tensor, y: Tensor) -> Tensor:
    """Absolute angle theta(x, y) in [0, pi] between rows of ``x`` and ``y``.

    ``cos = <x, y> / max(||x|| ||y||, eps)`` and ``theta = atan2(sqrt(1 - cos^2), cos)``.
    The square root is taken only where ``1 - cos^2 > 0``: parallel vectors get theta = 0 and
    a zero vector gets theta = pi / 2, both with finite gradients instead of NaN. Computed in
    float64 (cheap at embedding size): in float32, 1 - cos^2 of parallel vectors is ~1e-7,
    an angle error of ~3e-4 rad.
    """
    x, y = x.double(), y.double()
    norms = torch.linalg.vector_norm(x, dim=-1) * torch.linalg.vector_norm(y, dim=-1)
    cos = (x * y).sum(-1) / norms.clamp_min(COS_EPS)
    sin2 = 1.0 - cos * cos
    positive = sin2 > 0
    # double-where: the untaken branch must have a finite gradient too
    sin = torch.where(
        positive, torch.where(positive, sin2, torch.ones_like(sin2)).sqrt(), torch.zeros_like(sin2)
    )
    return torch.atan2(sin, cos).float()


def rap_distance_parts(x: Tensor, y: Tensor) -> tuple[Tensor, Tensor]:
    """Def. 5.4's two parts: the norm part ``||x||^2 + ||y||^2`` and the angle ``theta(x, y)``."""
    x, y = x.float(), y.float()
    return x.pow(2).sum(-1) + y.pow(2).sum(-1), angle(x, y)


def rap_distance(x: Tensor, y: Tensor, k: float | Tensor = 1e-5) -> Tensor:
    """RAP's embedding distance, Def. 5.4 (the MICo approximation):
    ``d(x, y) = ||x||^2 + ||y||^2 + k * theta(x, y)``."""
    norm_part, theta = rap_distance_parts(x, y)
    return norm_part + k * theta


def mico_distance(x: Tensor, y: Tensor, beta: float = 0.1) -> Tensor:
    """MICo's online distance (Castro et al. 2021, Sec. 5; paper Sec. 4.3):
    ``U(x, y) = (||x||^2 + ||y||^2) / 2 + beta * theta(x, y)``."""
    x, y = x.float(), y.float()
    return 0.5 * (x.pow(2).sum(-1) + y.pow(2).sum(-1)) + beta * angle(x, y)


def gaussian_w2(mu_x: Tensor, sigma_x: Tensor, mu_y: Tensor, sigma_y: Tensor) -> Tensor:
    """Closed-form 2-Wasserstein distance between diagonal Gaussians (DBC, Zhang et al. 2021, Eq. 4):
    ``W2 = sqrt(||mu_x - mu_y||^2 + ||sigma_x - sigma_y||^2)``."""
    sq = (mu_x - mu_y).float().pow(2).sum(-1) + (sigma_x - sigma_y).float().pow(2).sum(-1)
    return _safe_sqrt(sq)


def per_dim_gaussian_w2(mu_x: Tensor, sigma_x: Tensor, mu_y: Tensor, sigma_y: Tensor) -> Tensor:
    """The released RAP code's next-state term (RAP_SPEC.md section 3): 2-Wasserstein distance of
    each dimension's 1-D Gaussians, averaged over dimensions,
    ``mean_k sqrt((mu_xk - mu_yk)^2 + (sigma_xk - sigma_yk)^2)``."""
    sq = (mu_x - mu_y).float().pow(2) + (sigma_x - sigma_y).float().pow(2)
    return _safe_sqrt(sq).mean(-1)


def _safe_sqrt(sq: Tensor) -> Tensor:
    positive = sq > 0
    return torch.where(positive, torch.where(positive, sq, torch.ones_like(sq)).sqrt(), torch.zeros_like(sq))
