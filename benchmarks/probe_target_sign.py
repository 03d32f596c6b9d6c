"""Probe: the sign of Eq. 15's reward-corrected targets in a checkpointed RAPSAC run's replay buffer.

Eq. 11 subtracts the reward head's variances, ``|r_i - r_j|^2 - sigma_r(s_i)^2 - sigma_r(s_j)^2``. Where the
rewards hardly vary at a state (the pendulum's), sigma_r is the head's own error, and a pair whose rewards
differ by less than it gets a negative target, which asks for ``d < gamma d'`` (docs/learning.md 1as). For the
latest checkpoint of each checkpoint folder (as ``sb3_rap.callbacks.checkpoint`` and ``probe_branch.py`` write
them: the model with its replay buffer) this reads ``--samples`` transitions, from the whole buffer (what the updates
sample) and from its newest ``--newest``, pairs them at random as the objective does, and prints: the head's
mean sigma and its root mean squared error, the share of negative targets, the share of pairs whose two rewards
are both above ``--near`` (near the top, for the pendulum), the share of negative targets among those, and
their mean size ``|target|`` as a share of the batch's mean size.

    python benchmarks/probe_target_sign.py results/probe_branch/PixelPendulum-natural-v0/rapsac/seed*/trunk
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch as th

from sb3_rap.nn.losses import rap_target


def target_signs(rewards: th.Tensor, mu: th.Tensor, sigma: th.Tensor, pairs: th.Tensor, near: float) -> dict:
    """The shares of one batch's pairs ``(i, pairs[i])``: see the module's docstring."""
    target = rap_target(rewards, rewards[pairs], sigma, sigma[pairs])
    close = (rewards > near) & (rewards[pairs] > near)
    negative = target < 0
    return {
        "sigma": float(sigma.mean()),
        "rmse": float((mu - rewards).pow(2).mean().sqrt()),
        "negative": float(negative.float().mean()),
        "near": float(close.float().mean()),
        "negative_near": float(negative[close].float().mean()) if close.any() else float("nan"),
        # how large the near-top targets are beside the batch's (the scaled square's scale is the batch mean)
        "size_near": float(target[close].abs().mean() / target.abs().mean()) if close.any() else float("nan"),
    }


def probe(folder: Path, samples: int, newest: int, near: float, seed: int) -> dict[str, dict]:
    """``{"buffer": shares, "newest": shares}`` of the latest checkpoint in one checkpoint folder."""
    from sb3_rap.algos.rapsac import RAPSAC
    from sb3_rap.callbacks.checkpoint import latest_checkpoint, load_checkpoint

    checkpoint = latest_checkpoint(folder)
    if checkpoint is None:
        raise SystemExit(f"{folder} holds no complete checkpoint (no latest.json): pass a checkpoint folder")
    model = load_checkpoint(RAPSAC, checkpoint, env=None, device="cpu")
    buffer = model.replay_buffer
    size = buffer.size()
    rng = np.random.default_rng(seed)
    generator = th.Generator().manual_seed(seed)
    indices = {
        "buffer": rng.integers(0, size, samples),
        # buffer.pos is the next slot to write: the newest transitions are just below it, modulo a full buffer
        "newest": (buffer.pos - 1 - rng.integers(0, min(newest, size), samples)) % buffer.buffer_size,
    }
    out = {}
    for name, index in indices.items():
        data = buffer._get_samples(index)
        with th.no_grad():
            mu, sigma = model.objective.reward_head(model.policy.trunk_and_embed(data.observations)[1])
        pairs = th.randperm(samples, generator=generator)
        out[name] = target_signs(data.rewards.squeeze(-1), mu.squeeze(-1), sigma.squeeze(-1), pairs, near)
    return out


def table(results: dict[str, dict[str, dict]]) -> list[str]:
    """One markdown row per checkpoint: the whole buffer's shares, then the newest transitions'."""
    lines = [
        (
            "| checkpoint | sigma_r / rmse | negative | pairs near the top | negative among them | their size"
            " | newest: sigma_r / rmse | negative | near the top | negative among them | their size |"
        ),
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, parts in results.items():
        cells = [
            f"{s['sigma']:.2f} / {s['rmse']:.2f} | {s['negative']:.0%} | {s['near']:.0%} | {s['negative_near']:.0%}"
            f" | {s['size_near']:.1e}"
            for s in (parts["buffer"], parts["newest"])
        ]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "folders", nargs="+", type=Path, help="checkpoint folders (their latest checkpoint is read)"
    )
    parser.add_argument("--samples", type=int, default=1024)
    parser.add_argument("--newest", type=int, default=1000, help="how many of the newest transitions")
    parser.add_argument("--near", type=float, default=-1.0, help="a reward above it is near the top")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    th.set_num_threads(1)
    results = {}
    for folder in args.folders:
        name = next((p for p in folder.parts if p.startswith("seed")), str(folder))
        results[name] = probe(folder, args.samples, args.newest, args.near, args.seed)
    print("\n".join(table(results)))


if __name__ == "__main__":
    main()
