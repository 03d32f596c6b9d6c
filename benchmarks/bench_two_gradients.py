"""Two gradients of the paper's encoder from one forward pass: ways to get them, side by side in one run.

Algorithm 1's separate encoder step needs the encoder's gradient of the critic loss and, apart, of
the auxiliary loss (each for its own Adam). With the cotangents at the embedding z fixed (what the
heads give back, random here), the candidates are:

- ``one backward``: one VJP (the cost of ``aux_update="joint"``, i.e. of PixelSAC), for reference;
- ``two backward``: today's path, ``autograd.grad(..., retain_graph=True)`` then a second VJP;
- ``batched VJP``: one ``autograd.grad(..., is_grads_batched=True)`` with both cotangents stacked;
- ``torch.func vjp+vmap``: ``torch.func.vjp`` of ``functional_call`` and ``vmap`` over the two
  cotangents (fp32 only: under bf16 autocast torch 2.13 raises a dtype error in its batched backward).

Every candidate includes the forward pass (batch 128, 9x84x84) and is checked against ``two backward``.

    python benchmarks/bench_two_gradients.py --rounds 5
    python benchmarks/bench_two_gradients.py --rounds 5 --bf16
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time

import gymnasium as gym
import numpy as np
import torch
from torch.func import functional_call, vjp, vmap

from sb3_rap.nn.encoders import PixelEncoder


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--bf16", action="store_true", help="forward under bf16 autocast")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's)")
    args = parser.parse_args()
    if args.threads is not None:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    encoder = PixelEncoder(gym.spaces.Box(0, 255, (9, 84, 84), np.uint8))
    dtype = torch.bfloat16 if args.bf16 else torch.float32
    x = torch.rand(args.batch, 9, 84, 84).to(dtype=dtype, memory_format=torch.channels_last)
    params = list(encoder.parameters())
    g_critic, g_aux = torch.randn(2, args.batch, encoder.features_dim)

    def autocast():
        return torch.autocast("cpu", dtype=torch.bfloat16) if args.bf16 else contextlib.nullcontext()

    def forward() -> torch.Tensor:
        with autocast():
            return encoder(x)

    def one_backward():
        return torch.autograd.grad(forward(), params, g_critic), None

    def two_backward():
        z = forward()
        aux = torch.autograd.grad(z, params, g_aux, retain_graph=True)
        return torch.autograd.grad(z, params, g_critic), aux

    def batched_vjp():
        grads = torch.autograd.grad(forward(), params, torch.stack([g_critic, g_aux]), is_grads_batched=True)
        return [g[0] for g in grads], [g[1] for g in grads]

    named = {name: p.detach() for name, p in encoder.named_parameters()}

    def func_vjp_vmap():
        def f(p):
            with autocast():
                return functional_call(encoder, p, (x,))

        _, vjp_fn = vjp(f, named)
        (grads,) = vmap(vjp_fn)(torch.stack([g_critic, g_aux]))
        return [grads[n][0] for n in named], [grads[n][1] for n in named]

    candidates = {"one backward": one_backward, "two backward": two_backward, "batched VJP": batched_vjp}
    if not args.bf16:
        candidates["torch.func vjp+vmap"] = func_vjp_vmap
    reference = two_backward()
    for name, run in candidates.items():
        got = run()
        errors = [
            ((r - g).abs().max() / r.abs().max().clamp_min(1e-30)).item()
            for ref, out in zip(reference, got)
            if out is not None
            for r, g in zip(ref, out)
        ]
        print(f"{name}: largest relative difference to two backward {max(errors):.1e}")

    seconds: dict[str, list[float]] = {name: [] for name in candidates}
    for _ in range(args.rounds):
        for name, run in candidates.items():
            start = time.perf_counter()
            run()
            seconds[name].append(time.perf_counter() - start)
    base = statistics.median(seconds["two backward"])
    print(
        f"\ntorch {torch.__version__}, {torch.get_num_threads()} threads, batch {args.batch}, 9x84x84, "
        f"{'bf16 autocast' if args.bf16 else 'fp32'}, median of {args.rounds} rounds (forward included)\n"
    )
    print("| candidate | ms | ratio to two backward |\n| --- | --- | --- |")
    for name, values in seconds.items():
        print(f"| {name} | {1000 * statistics.median(values):.0f} | {statistics.median(values) / base:.2f} |")


if __name__ == "__main__":
    main()
