"""Probe: how far apart does phi put what the two extreme torques do from one state?

Plays a reference model's deterministic policy (``--reference``, a model that learned) for 5 held-out
episodes of bench_learning's evaluation (seeds 10000-10004), 50 agent steps each. At every state it copies
the environment twice and steps one copy with the action -1 and the other with +1 (the same background
frame, the same distractors), so the two next observations differ only by what the torque did to the
agent's pendulum. For each model it prints the mean distance ``||phi(s'_-) - phi(s'_+)||`` of those pairs,
the mean distance between random pairs of the visited states, and their ratio. A critic can only value
the torque by what its embedding keeps of the torque's consequences: a lower ratio keeps less of them,
relative to the spread between states (docs/learning.md section 1w). Models saved by ``--trace`` are read
too.

    python benchmarks/probe_action_consequences.py <seed15_trace/step*.zip ...> --reference <seed13.zip>
"""

from __future__ import annotations

import copy
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, embed, load_saved_model, saved_model_name, saved_models_parser, task_of


def torque_pairs(
    reference, task: str, episodes: int, steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(states, next observations after -1, next observations after +1) along the reference's episodes."""
    env = gym.make(task, split="eval", **PIXEL_ENV[task]).unwrapped
    states, low, high = [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=10_000 + episode)
        for _ in range(steps):
            states.append(obs)
            for action, nexts in ((-1.0, low), (1.0, high)):
                nexts.append(copy.deepcopy(env).step(np.array([action], np.float32))[0])
            obs = env.step(reference.predict(obs, deterministic=True)[0])[0]
    return np.array(states), np.array(low), np.array(high)


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--reference", type=Path, required=True, help="a seed<k>.zip that learned")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--steps", type=int, default=50)
    args = parser.parse_args()
    th.set_num_threads(1)
    states, low, high = torque_pairs(
        load_saved_model(args.reference), task_of(args.reference), args.episodes, args.steps
    )
    pairs = np.random.default_rng(0).permutation(len(states))
    print(f"{len(states)} states along {args.reference}\n")
    print("| model | torque pair distance | random pair distance | ratio |")
    print("| --- | --- | --- | --- |")
    for path in args.models:
        model = load_saved_model(path)
        z_low, z_high, z = (embed(model, o) for o in (low, high, states))
        torque = (z_low - z_high).norm(dim=1).mean().item()
        spread = (z - z[pairs]).norm(dim=1).mean().item()
        print(
            f"| {saved_model_name(path)} | {torque:.2f} | {spread:.2f} | {torque / spread:.3f} |", flush=True
        )


if __name__ == "__main__":
    main()
