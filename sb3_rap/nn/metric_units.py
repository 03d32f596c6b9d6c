"""The units of Def. 5.4's two parts, fitted to Eq. 15's targets (ours; docs/learning.md section 1l).

Def. 5.4, ``d(x, y) = ||x||^2 + ||y||^2 + k theta(x, y)``, measures distances in a fixed unit: one unit of
squared embedding norm, and k per radian. Eq. 15 fits ``x = d - gamma d'`` to ``|E r_i - E r_j|``. With
``||z||^2`` about the same for every state, the norm part of ``x`` is about ``2 (1 - gamma) ||z||^2``, so
Eq. 15 asks for ``||z||^2 ~ E|r_i - r_j| / (2 (1 - gamma))``, while the embedding's LayerNorm holds it
near ``n``. Where the reward gaps are small (an alive bonus), the loss shrinks the norms, which the
LayerNorm allows only by giving every state nearly the same embedding.

``MetricUnits`` measures the two parts in units ``c`` and ``k`` instead,
``d_u(x, y) = c (||x||^2 + ||y||^2) + k theta(x, y)``, with ``(c, k) >= 0`` the least-squares fit of the
pairs' ``c x_norm + k x_angle`` to the target's signed root. At that fit the loss has no gradient along
a rescaling of every norm (it equals the gradient along ``c``), so the scale of Eq. 15's targets goes
into the units and not into the embedding. The fit reads running averages of its moments, without
gradient.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


def nonnegative_fit(moments: Tensor) -> Tensor:
    """``argmin_{c, k >= 0} E (c a + k b - y)^2`` from ``moments = (E a^2, E ab, E b^2, E ay, E by)``.

    The unconstrained solution if it is nonnegative, else the better of the two one-unit fits (the
    other unit 0), else (0, 0). A ridge of 1e-9 of the trace keeps collinear parts solvable.
    :return: (c, k)
    """
    aa, ab, bb, ay, by = moments.double().unbind()
    ridge = 1e-9 * (aa + bb) + 1e-30
    aa, bb = aa + ridge, bb + ridge
    det = aa * bb - ab * ab
    candidates = torch.stack(
        [
            torch.stack([(ay * bb - by * ab) / det, (aa * by - ab * ay) / det]),
            torch.stack([ay / aa, torch.zeros_like(ay)]),
            torch.stack([torch.zeros_like(by), by / bb]),
            torch.zeros(2, dtype=aa.dtype, device=aa.device),
        ]
    )
    c, k = candidates.unbind(-1)
    # E (c a + k b - y)^2 without its constant E y^2
    error = aa * c * c + 2 * ab * c * k + bb * k * k - 2 * (ay * c + by * k)
    error = torch.where((c >= 0) & (k >= 0), error, torch.full_like(error, float("inf")))
    return candidates[error.argmin()].float()


def scale_fit(moments: Tensor, angle_weight: float) -> Tensor:
    """``(s, s k)`` with ``s = argmin_{s >= 0} E (s (a + k b) - y)^2``: Def. 5.4 with its k, in one fitted
    unit, from the same moments as :func:`nonnegative_fit`.
    :return: (c, k) = (s, s k)"""
    aa, ab, bb, ay, by = moments.double().unbind()
    xx = aa + 2 * angle_weight * ab + angle_weight**2 * bb
    scale = ((ay + angle_weight * by) / (xx + 1e-30)).clamp_min(0)
    return torch.stack([scale, scale * angle_weight]).float()


class MetricUnits(nn.Module):
    """The running fit of ``(c, k)``: ``update`` with each training batch's residual parts, ``units``
    to read them. Until a batch has been seen the units are ``(1, k0)``, Def. 5.4 as given.

    :param initial_angle_weight: k0, the angle unit before the first fit
    :param momentum: weight of the past in the running moments
    :param fixed_ratio: fit one unit ``s`` for the whole of Def. 5.4, ``(c, k) = (s, s k0)``
        (:func:`scale_fit`), instead of the two units apart
    """

    moments: Tensor
    fitted: Tensor
    seen: Tensor

    def __init__(
        self, initial_angle_weight: float, momentum: float = 0.99, fixed_ratio: bool = False
    ) -> None:
        super().__init__()
        self.momentum = momentum
        self.initial_angle_weight = float(initial_angle_weight)
        self.fixed_ratio = fixed_ratio
        self.register_buffer("moments", torch.zeros(5))
        self.register_buffer("fitted", torch.tensor([1.0, float(initial_angle_weight)]))
        self.register_buffer("seen", torch.tensor(False))

    def update(self, norm_part: Tensor, angle_part: Tensor, root_target: Tensor) -> None:
        """:param norm_part: each pair's ``||z_i||^2 + ||z_j||^2 - gamma (same of the next states)``
        :param angle_part: each pair's ``theta_ij - gamma theta'_ij``
        :param root_target: each pair's signed root of Eq. 15's target, ``sign(t) sqrt(|t|)``"""
        with torch.no_grad():
            a, b, y = norm_part.double(), angle_part.double(), root_target.double()
            batch = torch.stack(
                [(a * a).mean(), (a * b).mean(), (b * b).mean(), (a * y).mean(), (b * y).mean()]
            )
            averaged = self.momentum * self.moments.double() + (1 - self.momentum) * batch
            self.moments.copy_(torch.where(self.seen, averaged, batch).float())
            self.seen.fill_(True)
            if self.fixed_ratio:
                self.fitted.copy_(scale_fit(self.moments, self.initial_angle_weight))
            else:
                self.fitted.copy_(nonnegative_fit(self.moments))

    def units(self) -> Tensor:
        """(c, k), the norm and angle units."""
        return self.fitted
