"""Running means held in buffers: the objectives' reward moments and the critic's input scale."""

from __future__ import annotations

import torch
from torch import Tensor

MOMENTUM = 0.99  # weight of the past


def update_running_mean(buffer: Tensor, value: Tensor, momentum: float = MOMENTUM) -> None:
    """``buffer <- momentum * buffer + (1 - momentum) * value`` in place, or ``value`` while the buffer is
    still negative (nothing seen yet)."""
    with torch.no_grad():
        averaged = momentum * buffer + (1 - momentum) * value
        buffer.copy_(torch.where(buffer < 0, value, averaged))
