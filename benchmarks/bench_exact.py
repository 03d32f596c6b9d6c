"""Learned against exact (paper Sec. 4): on a chain whose reward noise differs from state to state, exact
RAP and exact shift-MICo rank the state pairs differently. Train the RAP objective and the MICo objective
alone (no RL) from vector observations and from the states rendered as small images over a random-noise
background, and report the Spearman correlation of each learned distance with exact RAP (and with exact
shift-MICo) over the distinct pairs.

    python benchmarks/bench_exact.py --seeds 0 1 2 3 4 --out results/bench_exact
"""

from __future__ import annotations

import argparse
import json
import time
from functools import partial
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from scipy.stats import spearmanr

from sb3_rap.metrics import (
    chain_world,
    exact_benchmark_rap_objective,
    pairwise_distances,
    rap_metric,
    shift_mico_metric,
    train_metric_encoder,
)
from sb3_rap.nn.distances import mico_distance, rap_distance
from sb3_rap.nn.encoders import PixelEncoder, VectorEncoder
from sb3_rap.objectives.mico import MICoObjective

N_STATES, IMAGE = 10, 16
# Reward noise std falls from 12 in state 0 to 0 in state 9: E|r_i - r_j| (shift-MICo) is inflated
# most where the noise is large, E(r_i - r_j)^2 - Var r_i - Var r_j (RAP, Eq. 11) is not.
REWARD_STD = np.linspace(12.0, 0.0, N_STATES)
FEATURES, HIDDEN = 8, 64


def noisy_chain():
    return chain_world(N_STATES, gamma=0.5, p_right=0.7, reward_scale=20.0, reward_std=REWARD_STD)


def render(states: np.ndarray, rng: np.random.Generator) -> torch.Tensor:
    """State t as a red 4x4 block at column t + 1 of a 16x16 RGB image of uniform noise in [0, 0.6]."""
    images = rng.uniform(0.0, 0.6, (len(states), 3, IMAGE, IMAGE)).astype(np.float32)
    for k, t in enumerate(states):
        images[k, :, 6:10, t + 1 : t + 5] = np.array([1.0, 0.0, 0.0], np.float32)[:, None, None]
    return torch.from_numpy(images)


def make_encoder(observation: str) -> torch.nn.Module:
    if observation == "vector":
        space = gym.spaces.Box(0.0, 1.0, (N_STATES,), np.float32)
        return VectorEncoder(space, FEATURES, hidden=(HIDDEN,))
    space = gym.spaces.Box(0, 255, (3, IMAGE, IMAGE), np.uint8)
    return PixelEncoder(space, FEATURES, kernels=(3, 3), channels=16, strides=(2, 1))


def make_objective(name: str, k: float):
    """``name``: "mico", or "rap" (Eq. 15's square), "rap-root", "rap-scaled_square" (RAPSAC's form), or
    "rap-fitted" (that form in fitted units, RAPSAC's default; k is the angle unit before the first fit,
    and the learned distance is measured in the units fitted at the end)."""
    if name == "rap-fitted":
        objective = exact_benchmark_rap_objective(FEATURES, 2, k, HIDDEN, "scaled_square", "fitted")
        return objective, objective.distance
    if name.startswith("rap"):
        form = name.removeprefix("rap-") if "-" in name else "square"
        return exact_benchmark_rap_objective(FEATURES, 2, k, HIDDEN, form), partial(rap_distance, k=k)
    return MICoObjective(beta=k), partial(mico_distance, beta=k)


def learned_matrix(encoder, distance, observation: str, renders: int = 8) -> np.ndarray:
    """The learned distance of every state pair; for images, averaged over ``renders`` backgrounds per
    state (held-out noise), each render of s_i against each of s_j."""
    states = np.arange(N_STATES)
    with torch.no_grad():
        if observation == "vector":
            return pairwise_distances(encoder(torch.eye(N_STATES)), distance)
        rng = np.random.default_rng(10_000)
        z = torch.stack([encoder(render(states, rng)) for _ in range(renders)], 1)  # (S, R, n)
        flat = z.reshape(N_STATES * renders, -1)
        d = pairwise_distances(flat, distance).reshape(N_STATES, renders, N_STATES, renders)
        return d.mean(axis=(1, 3))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--out", default="results/bench_exact")
    parser.add_argument("--objectives", nargs="+", help="only these (default: all), e.g. rap-root mico")
    args = parser.parse_args()
    torch.set_num_threads(1)
    mdp = noisy_chain()
    exact_rap, exact_shift = rap_metric(mdp).distance, shift_mico_metric(mdp).distance
    i, j = np.triu_indices(N_STATES, k=1)
    between = spearmanr(exact_rap[i, j], exact_shift[i, j]).statistic
    print(f"exact RAP vs exact shift-MICo: Spearman {between:.3f}")
    # objective, k (RAP's angle weight or MICo's beta): the paper's values, and a k that lets
    # ||x||^2 + ||y||^2 + k theta order a chain's pairs (docs/metrics.md); "rap-root" is the form of
    # RAPSAC's default (x fitted to the target's root, weight 0.1), "rap-scaled_square" the form whose
    # minimiser over reward noise is Eq. 12's (sb3_rap.nn.losses.rap_loss), "rap-fitted" RAPSAC's default
    variants = [("rap", 1e-5), ("rap", 10.0), ("rap-root", 1e-5), ("rap-root", 10.0)]
    variants += [
        ("rap-scaled_square", 1e-5),
        ("rap-scaled_square", 10.0),
        ("rap-fitted", 1e-5),
        ("rap-fitted", 10.0),
    ]
    variants += [("mico", 0.1), ("mico", 10.0)]
    variants = [v for v in variants if not args.objectives or v[0] in args.objectives]
    rows = []
    start = time.time()
    for observation in ("vector", "pixels"):
        for name, k in variants:
            for seed in args.seeds:
                torch.manual_seed(seed)
                encoder = make_encoder(observation)
                objective, distance = make_objective(name, k)
                if observation == "vector":
                    table = torch.eye(N_STATES)
                    observe = lambda states, rng, table=table: table[states]
                else:
                    observe = render
                train_metric_encoder(mdp, encoder, objective, observe, steps=args.steps, seed=seed)
                d = learned_matrix(encoder, distance, observation)
                row = dict(
                    observation=observation,
                    objective=name,
                    k=k,
                    seed=seed,
                    spearman_rap=float(spearmanr(d[i, j], exact_rap[i, j]).statistic),
                    spearman_shift_mico=float(spearmanr(d[i, j], exact_shift[i, j]).statistic),
                )
                rows.append(row)
                print(f"[{time.time() - start:.0f}s] {row}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "rows.json").write_text(json.dumps(rows, indent=1))
    lines = [
        f"exact RAP vs exact shift-MICo: Spearman {between:.3f}",
        "",
        "| observations | objective | k | Spearman vs exact RAP (per seed) | median | vs exact shift-MICo (median) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for observation in ("vector", "pixels"):
        for name, k in variants:
            sel = [r for r in rows if (r["observation"], r["objective"], r["k"]) == (observation, name, k)]
            per_seed = ", ".join(f"{r['spearman_rap']:.2f}" for r in sel)
            lines.append(
                f"| {observation} | {name} | {k:g} | {per_seed} | {np.median([r['spearman_rap'] for r in sel]):.3f} "
                f"| {np.median([r['spearman_shift_mico'] for r in sel]):.3f} |"
            )
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
