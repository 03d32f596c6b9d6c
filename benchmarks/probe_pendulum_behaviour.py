"""Probe: what does a saved pixel-Pendulum policy do with its pendulum?

Plays each model's deterministic policy for 5 of bench_learning's held-out evaluation episodes (seeds
10000-10004) and prints the mean return, the share of agent steps with the agent's pendulum within 0.5 rad
of upright, the full turns per episode (the unwrapped angle's travel over 2 pi), the mean |action| and the
mean |angular velocity|. A policy that balances stays upright; one that spins passes the top every turn
(docs/learning.md section 1w). Models saved by ``--trace`` are read too.

    python benchmarks/probe_pendulum_behaviour.py results/bench_learning/<grid>/runs/PixelPendulum-*/*/seed*.zip
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, load_saved_model, saved_model_name, saved_models_parser, task_of


def behaviour(model, env, episodes: int) -> tuple[float, float, float, float, float]:
    """(return, share upright, turns per episode, mean |action|, mean |velocity|) over ``episodes``."""
    returns, upright, turns, actions, speeds = [], [], [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=10_000 + episode)
        done, total, travel, previous = False, 0.0, 0.0, None
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            theta, velocity = env.unwrapped._pendulum.state
            if previous is not None:
                travel += float(np.angle(np.exp(1j * (theta - previous))))
            previous, total, done = theta, total + float(reward), terminated or truncated
            upright.append(abs(np.angle(np.exp(1j * theta))) < 0.5)
            actions.append(abs(float(action[0])))
            speeds.append(abs(float(velocity)))
        returns.append(total)
        turns.append(abs(travel) / (2 * np.pi))
    return tuple(float(np.mean(v)) for v in (returns, upright, turns, actions, speeds))


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=5)
    args = parser.parse_args()
    th.set_num_threads(1)
    print("| model | return | upright | turns per episode | mean \\|action\\| | mean \\|velocity\\| |")
    print("| --- | --- | --- | --- | --- | --- |")
    for path in args.models:
        task = task_of(path)
        env = gym.make(task, split="eval", **PIXEL_ENV[task])
        ret, up, turns, action, speed = behaviour(load_saved_model(path), env, args.episodes)
        print(
            f"| {saved_model_name(path)} | {ret:.0f} | {up:.2f} | {turns:.1f} | {action:.2f} | {speed:.2f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
