"""Weight initialisation of the released RAP code (SAC-AE's, RAP_SPEC.md section 3b), reimplemented.

The paper is silent on initialisation. With PyTorch's defaults the paper's encoder starts nearly
collapsed (pairwise cosine of real 84x84 frames ~0.97 at init, ~0.84 with this one) and the variance
in front of its final LayerNorm is ~2e-4, close to LayerNorm's eps.
"""

from __future__ import annotations

import torch
from torch import nn

WEIGHT_INITS = ("orthogonal", "torch")


def orthogonal_init(module: nn.Module) -> None:
    """Linear: orthogonal weight, zero bias. Conv2d: delta-orthogonal (every weight 0 except the
    kernel centre, an orthogonal matrix with ReLU gain), zero bias. Other modules are left as they are.
    Use with ``model.apply(orthogonal_init)``."""
    if isinstance(module, nn.Linear):
        nn.init.orthogonal_(module.weight)
        if module.bias is not None:
            nn.init.zeros_(module.bias)
    elif isinstance(module, nn.Conv2d):
        with torch.no_grad():
            module.weight.zero_()
            centre_h, centre_w = module.weight.shape[2] // 2, module.weight.shape[3] // 2
            centre = torch.empty(module.weight.shape[:2])
            nn.init.orthogonal_(centre, gain=nn.init.calculate_gain("relu"))
            module.weight[:, :, centre_h, centre_w] = centre
        if module.bias is not None:
            nn.init.zeros_(module.bias)


def initialise(module: nn.Module, weight_init: str) -> None:
    """:param module: networks to initialise in place
    :param weight_init: "orthogonal" (:func:`orthogonal_init`, the released code's) or "torch"
        (PyTorch's defaults, left untouched)"""
    if weight_init not in WEIGHT_INITS:
        raise ValueError(f"weight_init must be one of {WEIGHT_INITS}, got {weight_init!r}")
    if weight_init == "orthogonal":
        module.apply(orthogonal_init)
