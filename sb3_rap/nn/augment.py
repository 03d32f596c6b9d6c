"""DrQ's image augmentation (Yarats et al. 2021, "Image Augmentation Is All You Need"): random shift."""

from __future__ import annotations

import torch
from torch import Tensor


def shift(images: Tensor, shifts: Tensor, pad: int = 4) -> Tensor:
    """Replicate-pad each image by ``pad`` pixels and crop it back to its size at offset ``shifts``.

    Output pixel (h, w) of image b is input pixel ``(clamp(h + dy_b - pad), clamp(w + dx_b - pad))``,
    which is exactly the crop of the replicate-padded image; it works on any dtype (uint8 included).

    :param images: (B, C, H, W)
    :param shifts: (B, 2) integer offsets (dy, dx) into the padded image, each in [0, 2 * pad];
        (pad, pad) gives the image back
    :param pad: padding on each side
    :return: the shifted images, same shape and dtype
    """
    b, c, h, w = images.shape
    dy, dx = shifts[:, 0:1].to(images.device), shifts[:, 1:2].to(images.device)
    rows = (torch.arange(h, device=images.device) + dy - pad).clamp(0, h - 1)  # (B, H)
    cols = (torch.arange(w, device=images.device) + dx - pad).clamp(0, w - 1)  # (B, W)
    out = images.gather(2, rows[:, None, :, None].expand(b, c, h, w))
    return out.gather(3, cols[:, None, None, :].expand(b, c, h, w))


def random_shift(images: Tensor, pad: int = 4) -> Tensor:
    """DrQ's random shift: replicate-pad by ``pad`` and random-crop back to the original size,
    with an independent offset per image (``pad=4`` for 84x84 in DrQ)."""
    shifts = torch.randint(0, 2 * pad + 1, (images.shape[0], 2), device=images.device)
    return shift(images, shifts, pad)
