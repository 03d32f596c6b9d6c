"""Exact behavioural metrics on a small grid world: pi-bisimulation, MICo, shift-MICo and RAP.

Prints the fixed-point solves and the paper's bound checks, and saves the four distance matrices
side by side. With ``--learned-seeds N`` it also trains the RAP loss alone (learned reward and
dynamics heads, no RL) on a chain MDP, N seeds, and prints the Spearman correlation of the learned
embedding distance with exact RAP over distinct state pairs.

    python examples/exact_metrics.py                       # figure: results/exact_metrics.png
    python examples/exact_metrics.py --out my.png --learned-seeds 4 [--angle-weight 1e-5]
"""

from __future__ import annotations

import argparse
from functools import partial
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch

from sb3_rap.metrics import (
    bisimulation_metric,
    chain_world,
    compare_to_exact,
    expected_abs_reward_gap,
    grid_world,
    mico_metric,
    rap_metric,
    shift_mico_metric,
    train_rap_encoder,
)
from sb3_rap.nn.distances import rap_distance


def bound_report(name: str, d: np.ndarray, gap: np.ndarray) -> str:
    """One line: how the value bound |V_i - V_j| <= d(i, j) fares over the distinct pairs i < j.

    :param name: metric name
    :param d: its distance matrix
    :param gap: the matrix of |V_i - V_j|
    """
    i, j = np.triu_indices(len(d), k=1)
    slack = d[i, j] - gap[i, j]
    return (
        f"{name:>15}: |V_i - V_j| <= d on {np.mean(slack >= -1e-7):6.1%} of pairs i < j "
        f"(min slack {slack.min():+.2e}), self-distance mean {np.diag(d).mean():.3f}"
    )


def plot(matrices: dict[str, np.ndarray], size: int, path: Path) -> None:
    """Save the distance matrices side by side on one colour scale.

    :param matrices: panel title -> (S, S) distance matrix
    :param size: grid side (for the axis labels)
    :param path: PNG to write
    """
    fig, axes = plt.subplots(1, len(matrices), figsize=(4.6 * len(matrices), 4.6), constrained_layout=True)
    vmax = max(d.max() for d in matrices.values())  # one colour scale: the panels compare directly
    for ax, (title, d) in zip(axes, matrices.items()):
        im = ax.imshow(d, cmap="viridis", interpolation="nearest", vmin=0.0, vmax=vmax)
        ax.set_title(title, fontsize=11)
        ax.set_xlabel(f"state j (row * {size} + col)")
        ax.set_ylabel("state i")
        ticks = np.arange(0, size * size, size)
        ax.set_xticks(ticks)
        ax.set_yticks(ticks)
        fig.colorbar(im, ax=ax, shrink=0.85, label="distance")
    fig.suptitle(f"Exact behavioural metrics, {size}x{size} grid world, fixed stochastic policy", fontsize=13)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def learned_vs_exact(seeds: int, steps: int, k: float, reward_scale: float) -> None:
    """Train the RAP loss alone on a chain MDP for each seed and print Spearman vs exact RAP.

    :param seeds: number of seeds (0, 1, ...)
    :param steps: gradient steps per seed
    :param k: angle weight of the embedding distance (Def. 5.4)
    :param reward_scale: reward of landing on the chain's last state (noise std: a tenth of it)
    """
    torch.set_num_threads(1)  # tiny networks: one thread is fastest
    # rewards up to 20 put the exact distances (~15) at the LayerNorm embedding's initial 2n = 16
    mdp = chain_world(10, gamma=0.5, p_right=0.7, reward_scale=reward_scale, reward_std=reward_scale / 10)
    obs = np.eye(mdp.n_states, dtype=np.float32)
    print(
        f"\nRAP loss alone on a 10-state chain (gamma 0.5, rewards up to {reward_scale:g}, k={k:g}, "
        f"{steps} steps), learned vs exact RAP:"
    )
    for seed in range(seeds):
        encoder = train_rap_encoder(mdp, obs, steps=steps, angle_weight=k, seed=seed)
        result = compare_to_exact(encoder, obs, mdp, distance=partial(rap_distance, k=k))
        print(
            f"  seed {seed}: Spearman {result.spearman:.3f}, "
            f"value-bound violations {result.violation_rate:.1%}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, default=Path("results") / "exact_metrics.png", help="PNG path")
    parser.add_argument("--size", type=int, default=5, help="grid side")
    parser.add_argument("--gamma", type=float, default=0.9, help="discount")
    parser.add_argument("--tol", type=float, default=1e-6, help="sup-norm accuracy of each metric")
    parser.add_argument("--learned-seeds", type=int, default=0, help="seeds of the learned run (0: skip)")
    parser.add_argument("--learned-steps", type=int, default=2000, help="gradient steps per seed")
    parser.add_argument("--angle-weight", type=float, default=10.0, help="k of Def. 5.4 (paper: 1e-5)")
    parser.add_argument("--reward-scale", type=float, default=20.0, help="chain reward of the last state")
    args = parser.parse_args()

    mdp = grid_world(size=args.size, gamma=args.gamma)
    v = mdp.value()
    gap = np.abs(v[:, None] - v[None, :])
    solvers = {
        "pi-bisimulation": bisimulation_metric,
        "MICo": mico_metric,
        "shift-MICo": shift_mico_metric,
        "RAP": rap_metric,
    }
    titles = {
        "pi-bisimulation": "π-bisimulation (Eq. 1, exact W1)\nzero self-distance",
        "MICo": "MICo (Eq. 3)\nself-distance > 0",
        "shift-MICo": "shift-MICo (Def. 4.1)\nlooser: ≥ MICo everywhere",
        "RAP": "RAP (Eq. 9)\n= MICo here (deterministic P)",
    }
    d = {}
    print(
        f"{args.size}x{args.size} grid world, gamma {args.gamma}, "
        f"policy (up, down, left, right) = {tuple(mdp.pi[0])}"
    )
    for name, solve in solvers.items():
        result = solve(mdp, tol=args.tol)
        d[name] = result.distance
        print(
            f"{name:>15}: {result.iterations} iterations, residual {result.residual:.1e}, "
            f"error bound {result.error_bound:.1e}"
        )
    print("\nValue bounds (Theorems 3.2, 3.4, 4.3, 5.3):")
    for name in solvers:
        print(bound_report(name, d[name], gap))
    looser = bool((d["MICo"] <= d["shift-MICo"] + 1e-7).all())
    print(f"\nd_MICo <= d_shift-MICo everywhere (Thm 4.3): {looser}")
    print(f"RAP == MICo (deterministic transitions): {np.allclose(d['RAP'], d['MICo'], atol=1e-5)}")
    mirror = np.array([col * args.size + row for row in range(args.size) for col in range(args.size)])
    pairs = np.arange(mdp.n_states), mirror
    print(
        f"states (row, col) and (col, row) mirror each other (grid and policy are symmetric about the "
        f"diagonal): max pi-bisimulation distance {d['pi-bisimulation'][pairs].max():.1e}, "
        f"max MICo {d['MICo'][pairs].max():.2f}"
    )
    self_gap = np.diag(expected_abs_reward_gap(mdp))
    varies = np.ptp(mdp.R, axis=1) > 0
    print(
        f"Lemma 4.4: E|r_s - r_s'| > 0 at all {varies.sum()} states whose reward depends on the action: "
        f"{bool((self_gap[varies] > 0).all())}; = 0 at the {(~varies).sum()} others: "
        f"{bool((self_gap[~varies] == 0).all())}"
    )

    plot({titles[name]: d[name] for name in solvers}, args.size, args.out)
    print(f"\nfigure: {args.out}")
    if args.learned_seeds:
        learned_vs_exact(args.learned_seeds, args.learned_steps, args.angle_weight, args.reward_scale)


if __name__ == "__main__":
    main()
