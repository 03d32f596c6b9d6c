"""Gradient steps per second of RAPSAC's update, side by side in one run, as ratios to SB3's SAC.

Variants, all on the same buffer stream (random 3x84x84 frames stacked to 9x84x84), batch 128:

- ``SB3 SAC CnnPolicy``: stable_baselines3.SAC, its NatureCNN (separate actor and critic CNNs)
- ``PixelSAC``: the same pixel SAC as RAPSAC with the RAP loss switched off (paper encoder)
- ``RAPSAC``: the paper's encoder, RAP loss on, the default's one backward of critic + RAP loss
  (``aux_update="joint"``, docs/learning.md section 1i)
- ``separate``: ``aux_update="separate"``, Algorithm 1's own encoder step (the presets "paper" and
  "official"), which costs a second backward pass through the encoder
- ``... naive``: RAPSAC separate before the update-path work: Adam looping over tensors
  (``fused=False``) and the encoder in the default NCHW memory format (its input too)
- ``bf16`` variants: ``mixed_precision=True`` (autocast to bfloat16; fp32 stays the reference)

    python benchmarks/bench_update.py                    # 3 warm-up + 5 timed steps x 3 rounds
    python benchmarks/bench_update.py --steps 10 --rounds 5
    python benchmarks/bench_update.py --device cuda      # on a GPU (bf16 autocast on CUDA)
    python benchmarks/bench_update.py --fp32-only        # a CPU that emulates bf16
"""

from __future__ import annotations

import argparse

import torch
from stable_baselines3 import SAC

from common import ImageSpaces, check_device, fill, make_transitions, ratio_table, time_rounds
from sb3_rap import RAPSAC, PixelSAC
from sb3_rap.nn.encoders import PixelEncoder


class NCHWPixelEncoder(PixelEncoder):
    """The paper's encoder in the default memory format (the "naive" variant)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.convs.to(memory_format=torch.contiguous_format)

    def trunk(self, observations: torch.Tensor) -> torch.Tensor:
        return self.convs(observations.contiguous())


def variants(env: ImageSpaces, buffer: int, device: str) -> dict:
    naive = dict(optimizer_kwargs={}, features_extractor_class=NCHWPixelEncoder)
    common = dict(buffer_size=buffer, seed=0, device=device)
    separate = dict(aux_update="separate", **common)
    return {
        "SB3 SAC CnnPolicy": lambda: SAC("CnnPolicy", env, batch_size=128, **common),
        "RAPSAC naive fp32": lambda: RAPSAC("CnnPolicy", env, policy_kwargs=naive, **separate),
        "PixelSAC fp32": lambda: PixelSAC("CnnPolicy", env, **common),
        "RAPSAC separate fp32": lambda: RAPSAC("CnnPolicy", env, **separate),
        "RAPSAC fp32": lambda: RAPSAC("CnnPolicy", env, **common),
        "RAPSAC fixed units fp32": lambda: RAPSAC("CnnPolicy", env, metric_units="fixed", **common),
        "PixelSAC bf16": lambda: PixelSAC("CnnPolicy", env, mixed_precision=True, **common),
        "RAPSAC separate bf16": lambda: RAPSAC("CnnPolicy", env, mixed_precision=True, **separate),
        "RAPSAC bf16": lambda: RAPSAC("CnnPolicy", env, mixed_precision=True, **common),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--buffer", type=int, default=512)
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's)")
    parser.add_argument("--device", default="cpu", help="torch device of every variant, e.g. cuda")
    parser.add_argument(
        "--fp32-only",
        action="store_true",
        help="skip the bf16 variants (on a CPU without AMX or AVX512-BF16 bf16 is emulated, ~10x slower)",
    )
    args = parser.parse_args()
    check_device(args.device)
    if args.threads is not None:
        torch.set_num_threads(args.threads)

    env = ImageSpaces(84, 6)
    transitions = make_transitions(args.buffer, 84, 6)
    models = {
        name: fill(make(), transitions)
        for name, make in variants(env, args.buffer, args.device).items()
        if not (args.fp32_only and name.endswith("bf16"))
    }
    for model in models.values():
        model.train(gradient_steps=args.warmup, batch_size=128)
    runs = {
        name: (lambda m=m: m.train(gradient_steps=args.steps, batch_size=128)) for name, m in models.items()
    }
    rates = time_rounds(runs, args.steps, args.rounds)

    print(
        f"torch {torch.__version__}, {args.device}, {torch.get_num_threads()} threads, batch 128, 9x84x84, "
        f"{args.warmup} warm-up + {args.steps} timed steps x {args.rounds} rounds (median)"
    )
    print(ratio_table(rates, "SB3 SAC CnnPolicy"))
    for rap in ("RAPSAC fp32", "RAPSAC separate fp32", "RAPSAC bf16", "RAPSAC separate bf16"):
        pix = "PixelSAC " + rap.split()[-1]
        if rap in rates:
            print(f"{rap} cost over {pix} (wall): {rates[pix][0] / rates[rap][0]:.2f}x")
    print(
        f"RAPSAC separate fp32 after / before the update-path work (wall): "
        f"{rates['RAPSAC separate fp32'][0] / rates['RAPSAC naive fp32'][0]:.2f}x"
    )


if __name__ == "__main__":
    main()
