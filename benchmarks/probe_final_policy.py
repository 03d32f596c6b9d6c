"""Probe: where a trained pixel Pendulum policy loses its return, and whether the footage is the cause.

Loads models a ``bench_learning.py pixels`` grid saved (``seed<k>.zip``) and plays bench_learning's 10
evaluation episodes (seeds 10000-10009, deterministic actions) over three backgrounds: the held-out
footage (what the benchmark scores), the training footage, and none (the plain sky); the task, with its
distractor pendulum where it has one, is read from the model's path (``runs/<task>/<method>/``). For each it prints
the mean return and splits it into the swing-up (the agent steps until the pole first stays within
0.3 rad of upright for 10 steps) and the balance after it: the cost there per step, the mean |theta| and
|u|, and how many episodes never settle; below the table, each model's episode returns on the held-out
footage, in episode order (docs/learning.md section 1n).

    python benchmarks/probe_final_policy.py results/probe_end/*/runs/PixelPendulum-natural-v0/*/seed4.zip
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from bench_learning import PIXEL_ENV, load_saved_model, saved_models_parser, task_of
from sb3_rap.envs.registration import pendulum_id

BACKGROUNDS = {  # name: (background, split)
    "held-out footage": ("natural", "eval"),
    "training footage": ("natural", "train"),
    "none": ("none", "eval"),
}
UPRIGHT, SETTLE = 0.3, 10


def episode(model, env, seed: int) -> dict:
    """One deterministic episode: its return, the settling step and the balance after it."""
    obs, _ = env.reset(seed=seed)
    thetas, rewards, actions, done = [], [], [], False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        theta = float(env.unwrapped._pendulum.state[0])
        thetas.append(abs((theta + np.pi) % (2 * np.pi) - np.pi))
        rewards.append(float(reward))
        actions.append(float(np.abs(action).mean()))
        done = terminated or truncated
    up = np.array(thetas) < UPRIGHT
    settled = next((t for t in range(len(up) - SETTLE + 1) if up[t : t + SETTLE].all()), len(up))
    after = slice(settled, None)
    return {
        "return": sum(rewards),
        "settle": settled,
        "swing_cost": sum(rewards[:settled]),
        "balance_cost": float(np.mean(rewards[after])) if settled < len(up) else np.nan,
        "theta": float(np.mean(np.array(thetas)[after])) if settled < len(up) else np.nan,
        "u": float(np.mean(np.array(actions)[after])) if settled < len(up) else np.nan,
    }


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    print(
        "| model | background | return | settling step (median) | swing-up return | balance reward per step "
        "| balance mean abs(theta) | balance mean abs(u) | never settled |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    held_out = {}
    for path in args.models:
        label = path.parent.name
        model, task = load_saved_model(path), task_of(path)
        distractor = bool(gym.spec(task).kwargs.get("distractors"))  # the same task over each background
        for name, (background, split) in BACKGROUNDS.items():
            env = gym.make(pendulum_id(background, distractor), split=split, **PIXEL_ENV[task])
            rows = [episode(model, env, 10_000 + k) for k in range(args.episodes)]
            col = {key: np.array([r[key] for r in rows], float) for key in rows[0]}
            if name == "held-out footage":
                held_out[f"{label} seed {path.stem.removeprefix('seed')}"] = col["return"]
            balanced = ~np.isnan(col["balance_cost"])
            mean_balanced = {key: col[key][balanced].mean() if balanced.any() else np.nan for key in col}
            print(
                f"| {label} seed {path.stem.removeprefix('seed')} | {name} | {col['return'].mean():.1f} "
                f"| {np.median(col['settle']):.0f} | {col['swing_cost'].mean():.1f} "
                f"| {mean_balanced['balance_cost']:.3f} | {mean_balanced['theta']:.3f} "
                f"| {mean_balanced['u']:.3f} | {int((~balanced).sum())} |"
            )
    print("\nreturns per episode on the held-out footage:")
    for name, returns in held_out.items():
        print(f"  {name}: " + ", ".join(f"{r:.0f}" for r in returns))


if __name__ == "__main__":
    main()
