"""Loss functions on tensors (pure: no networks, no state)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

RAP_FORMS = ("square", "signed_square", "root", "scaled_square", "operator_square")


def gaussian_nll(target: Tensor, mu: Tensor, sigma: Tensor) -> Tensor:
    """Gaussian negative log-likelihood (App. B.1.2), averaged over all elements:
    ``mean(0.5 * ((x - mu) / sigma)^2 + log sigma)``.

    App. B.1.2 prints only the squared term ``((x - mu) / (2 sigma))^2``; alone it is minimised by
    sigma -> infinity, so the log-normaliser of the NLL that sigma is meant to estimate is kept.
    """
    target, mu, sigma = target.float(), mu.float(), sigma.float()
    return (0.5 * ((target - mu) / sigma).pow(2) + sigma.log()).mean()


def rap_target(
    r_i: Tensor, r_j: Tensor, sigma_i: Tensor, sigma_j: Tensor, reward_correction: bool = True
) -> Tensor:
    """Eq. 15's reward-corrected target ``|r_i - r_j|^2 - sigma_i^2 - sigma_j^2`` (Eq. 11), without gradient
    into the reward head; ``reward_correction=False`` (App. D.1's ablation) keeps ``|r_i - r_j|^2``."""
    target = (r_i.float() - r_j.float()).pow(2)
    if reward_correction:
        target = target - sigma_i.detach().float().pow(2) - sigma_j.detach().float().pow(2)
    return target


def signed_root(target: Tensor) -> Tensor:
    """``sign(t) sqrt(|t|)``: a target of Eq. 15 on the scale of ``x = d - gamma d'`` (Eq. 12's
    ``|E r_i - E r_j|`` where the target is >= 0), kept negative where the reward correction made it so."""
    return target.sign() * target.abs().sqrt()


def rap_loss(
    d: Tensor,
    d_next: Tensor,
    r_i: Tensor,
    r_j: Tensor,
    sigma_i: Tensor,
    sigma_j: Tensor,
    gamma: float,
    reward_correction: bool = True,
    huber: bool = False,
    form: str = "square",
) -> Tensor:
    """RAP loss, Eq. 15 (policy-dependent form Eq. 23):

    ``mean[ ((d - gamma * d_next)^2 - (|r_i - r_j|^2 - sigma_i^2 - sigma_j^2))^2 ]``

    Eq. 15 squares Eq. 12's ``x = d - gamma * d_next = |E r_i - E r_j|`` so that the reward variances can
    correct the sampled gap, and ``x^2 = target`` then has two roots. Only ``x = +sqrt(target)``
    (``d >= gamma d_next``) is the operator's; from ``x < 0`` descent goes to ``x = -sqrt(target)``,
    shrinking ``d`` below ``gamma d_next``. ``form="signed_square"`` fits ``x |x|`` instead: the same loss
    for ``x >= 0``, the one root ``+sqrt(target)`` for a positive target. ``form="root"`` fits ``x`` to
    ``sqrt(max(target, 0))``: the same minimisers as Eq. 15 on the operator's side (``+sqrt(target)``, and
    ``x = 0`` where the target is <= 0), with a gradient linear in ``x`` where Eq. 15's is cubic.
    Over noisy rewards, though, its minimiser is the mean of the sampled roots, not the root of the
    mean target ``E(r_i - r_j)^2 - Var r_i - Var r_j`` that Eq. 11 corrects: a pair of equal mean
    rewards keeps ``x > 0`` from its noise, as in shift-MICo's ``E|r_i - r_j|`` (docs/learning.md 5).
    ``form="scaled_square"`` fits ``x |x|`` to the target, each pair's squared error divided by
    ``4 (x^2 + m)`` without gradient (``m`` the batch mean of ``|target|``): a Gauss-Newton step on
    ``x |x| = E target``, whose minimiser over the noise is Eq. 12's ``|E r_i - E r_j|``, with a gradient
    about ``2 (x - sqrt(target))`` near it and linear in ``x`` far from it. Where the mean target is
    negative (variances that overestimate the rewards' noise, e.g. a reward head's own error), its
    minimiser is ``x = -sqrt(-E target)``: ``d < gamma d'``, a contraction Eq. 12 never asks for.
    ``form="operator_square"`` is ``scaled_square`` with the target of a pair at ``x < 0`` floored at 0:
    on ``x >= 0`` the same loss, and below 0 a pull back to 0 or above, so its minimiser over the noise is
    Eq. 15's own on the operator's side, ``x = sqrt(max(E target, 0))``.

    :param d: embedding distance d(phi(s_i), phi(s_j)) (carries the encoder gradient)
    :param d_next: distance of the expected next states; a target, detached here
    :param r_i: rewards of the first pair members
    :param r_j: rewards of the second pair members
    :param sigma_i: reward-head std at s_i; Var[r_s] estimate of Eq. 11-13, detached here
    :param sigma_j: reward-head std at s_j
    :param gamma: discount
    :param reward_correction: subtract the variances (Eq. 11); False is App. D.1's ablation
    :param huber: smooth-L1 instead of the square (the released code's choice)
    :param form: "square" (Eq. 15), "signed_square", "root", "scaled_square" or "operator_square" (ours:
        the operator's root only)
    """
    if form not in RAP_FORMS:
        raise ValueError(f"form must be one of {RAP_FORMS}, got {form!r}")
    x = d.float() - gamma * d_next.detach().float()
    target = rap_target(r_i, r_j, sigma_i, sigma_j, reward_correction)
    if form == "root":
        lhs, target = x, target.clamp_min(0).sqrt()
    else:
        lhs = x * x.abs() if form != "square" else x.pow(2)
    if form in ("scaled_square", "operator_square"):  # the same scale for every noise draw: E target is kept
        scale = (4 * (x.detach().pow(2) + target.abs().mean())).clamp_min(1e-12).sqrt()
        if form == "operator_square":  # below the operator's side, back to x = 0 at least
            target = torch.where(x.detach() < 0, target.clamp_min(0), target)
        lhs, target = lhs / scale, target / scale
    if huber:
        return F.smooth_l1_loss(lhs, target)
    return (lhs - target).pow(2).mean()


def squared_or_huber(pred: Tensor, target: Tensor, huber: bool) -> Tensor:
    """Mean squared error, or smooth-L1 (Huber with delta 1) when ``huber``."""
    return F.smooth_l1_loss(pred, target) if huber else F.mse_loss(pred, target)
