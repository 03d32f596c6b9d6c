"""Probe: how much of the pendulum's state a trained pixel model's embedding still holds, linearly.

Loads models a ``bench_learning.py pixels`` grid saved (``seed<k>.zip``), plays 16 episodes on the
held-out footage (every second one with the first model's stochastic policy, the others with random
actions, the same observations for every model), and fits a ridge regression (scikit-learn's
``RidgeCV``) from phi(s), and from the actor's input (its head over the trunk), to the state under the
newest frame: ``cos theta``, ``sin theta`` and the angular velocity, and on a task with distractors
the same three of each distractor. It prints the R^2 on a held-out third of the observations
(docs/learning.md sections 1n and 1o): a metric that merged states the critic must tell apart would
show as a lower R^2 of the pendulum's state, one that takes the distractor out as a lower R^2 of its.
The task is read from each model's path.

    python benchmarks/probe_state_decoding.py results/probe_end/*/runs/PixelPendulum-natural-v0/*/seed4.zip
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th
from sklearn.linear_model import RidgeCV

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, load_saved_model, saved_models_parser, task_of


def observations_and_states(model, task: str, episodes: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """The observations of ``episodes`` held-out episodes and the states ``(cos, sin, theta_dot)`` of the
    pendulum, then of each distractor."""
    env = gym.make(task, split="eval", **PIXEL_ENV[task])
    env.action_space.seed(0)
    observations, states = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=500 + k)
        done = False
        while not done:
            pendulums = [env.unwrapped._pendulum, *env.unwrapped._distractors]
            observations.append(obs)
            states.append(
                [f(p.state[0]) if f else p.state[1] for p in pendulums for f in (np.cos, np.sin, None)]
            )
            action = model.predict(obs, deterministic=False)[0] if k % 2 == 0 else env.action_space.sample()
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    return np.stack(observations), np.array(states)


def held_out_r2(features: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """R^2 of each target column on the last third of a fixed shuffle, ridge fitted on the rest."""
    order = np.random.default_rng(0).permutation(len(targets))
    fit, test = order[: 2 * len(order) // 3], order[2 * len(order) // 3 :]
    ridge = RidgeCV(alphas=np.logspace(-3, 3, 13)).fit(features[fit], targets[fit])
    error = ((ridge.predict(features[test]) - targets[test]) ** 2).sum(0)
    return 1.0 - error / ((targets[test] - targets[test].mean(0)) ** 2).sum(0)


def main() -> None:
    parser = saved_models_parser(__doc__)
    args = parser.parse_args()
    th.set_num_threads(1)
    print(
        "| model | R^2 from phi(s): cos, sin, velocity (then each distractor's) "
        "| R^2 from the actor's input: cos, sin, velocity (then each distractor's) |"
    )
    print("| --- | --- | --- |")
    data = {}  # task: the first of its models' observations and states, shared by the others
    for path in args.models:
        model = load_saved_model(path)
        if task_of(path) not in data:
            data[task_of(path)] = observations_and_states(model, task_of(path))
        observations, states = data[task_of(path)]
        with th.no_grad():
            trunk, z = model.policy.trunk_and_embed(th.as_tensor(observations))
            actor_input = model.policy.actor_features(trunk, z)
        cells = [
            " / ".join(", ".join(f"{r:.2f}" for r in r2[i : i + 3]) for i in range(0, len(r2), 3))
            for r2 in (held_out_r2(f.float().numpy(), states) for f in (z, actor_input))
        ]
        print(
            f"| {path.parent.name} seed {path.stem.removeprefix('seed')} | {cells[0]} | {cells[1]} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
