"""Probe: how large the critic's (and encoder's) gradient norm is, against a clip such as the released code's 40.

Loads models a ``bench_learning.py pixels`` grid saved (``seed<k>.zip`` or ``--trace`` models, with their
optimisers), fills a fresh replay buffer with the policy's own stochastic steps on the training footage
(probe_policy_churn's), and makes ``--updates`` gradient steps without a clip, reading the total gradient
norm of the critic and its encoder at each (the TD and objective gradients together, as
``max_grad_norm`` would clip them). A clip under the smallest norm acts on every update (docs/learning.md 1ad).

    python benchmarks/probe_gradient_norm.py results/bench_learning/plain_bf16/runs/*/*/seed24.zip
"""

from __future__ import annotations

import numpy as np
import torch as th

from bench_learning import saved_model_name
from probe_policy_churn import fresh_buffer_parser, with_fresh_buffer


def gradient_norms(model, updates: int) -> list[float]:
    """The critic's total gradient norm at each of ``updates`` steps of ``model.train``, unclipped."""
    norms: list[float] = []
    clip = th.nn.utils.clip_grad_norm_

    def read(parameters, max_norm, *args, **kwargs):
        norm = clip(parameters, max_norm, *args, **kwargs)
        norms.append(float(norm))
        return norm

    model.max_grad_norm = float("inf")  # clip_grad_norm_ then returns the norm and scales nothing
    th.nn.utils.clip_grad_norm_ = read
    try:
        model.train(gradient_steps=updates, batch_size=model.batch_size)
    finally:
        th.nn.utils.clip_grad_norm_ = clip
    return norms


def main() -> None:
    args = fresh_buffer_parser(__doc__, fill=1000, updates=30).parse_args()
    th.set_num_threads(1)
    print("| model | gradient norm: median | min | max |")
    print("| --- | --- | --- | --- |")
    for path in args.models:
        model = with_fresh_buffer(path, args.fill)
        norms = gradient_norms(model, args.updates)
        print(f"| {saved_model_name(path)} | {np.median(norms):.1f} | {min(norms):.1f} | {max(norms):.1f} |")


if __name__ == "__main__":
    main()
