"""Whether bf16 autocast pays on a device: ``mixed_precision="auto"``.

bf16 autocast roughly doubles the update rate where the hardware computes bf16 natively (a CPU with
AMX or AVX512-BF16, a CUDA device with bf16 support), and makes it several times slower where it is
emulated: on a 2-core AMD EPYC without AVX-512, PixelSAC's bf16 update ran at a tenth of its fp32 rate
(docs/benchmarks.md).
"""

from __future__ import annotations

import torch


def native_bf16(device: torch.device) -> bool:
    """True where ``device`` computes bf16 natively: CUDA with bf16 support, a CPU with AMX tiles or
    AVX512-BF16 (torch's own CPU feature checks); False elsewhere (mps included)."""
    if device.type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        return torch.cpu._is_amx_tile_supported() or torch.cpu._is_avx512_bf16_supported()
    return False


def uses_bf16(mixed_precision: bool | str, device: torch.device) -> bool:
    """:param mixed_precision: True (bf16 autocast), False (fp32) or "auto" (bf16 where it is native)
    :return: whether the updates on ``device`` run under bf16 autocast"""
    if mixed_precision == "auto":
        return native_bf16(device)
    return bool(mixed_precision)
