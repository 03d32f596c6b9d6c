"""Probe: how much a trained pixel policy's return moves from one gradient step to the next.

The benchmark's final return is one evaluation of one set of parameters. This probe loads models a
``bench_learning.py pixels`` grid saved (``seed<k>.zip``, with their optimisers), fills a fresh replay
buffer with the policy's own stochastic steps on the training footage, then makes ``--updates`` more
gradient steps one at a time, and after each evaluates bench_learning's 10 episodes on the held-out
footage. It prints the returns' mean, std, min and max over the steps, and the policy's churn: the mean
absolute change of the deterministic action, and the relative change of the actor's input (its head
over the trunk), per gradient step, on a fixed set of held-out observations (docs/learning.md 1n).

    python benchmarks/probe_policy_churn.py results/probe_end/*/runs/PixelPendulum-natural-v0/*/seed4.zip
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.logger import Logger

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, evaluate, load_saved_model, saved_models_parser, task_of


def fill_buffer(model, task: str, steps: int, seed: int) -> None:
    """``steps`` transitions of the policy's stochastic actions on ``task``'s training footage."""
    env = gym.make(task, **PIXEL_ENV[task])
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        action, _ = model.predict(obs, deterministic=False)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        model.replay_buffer.add(
            obs[None], next_obs[None], action[None], np.array([reward]), np.array([terminated]), [{}]
        )
        obs = next_obs if not (terminated or truncated) else env.reset()[0]


def with_fresh_buffer(path, steps: int):
    """A saved model with a silent logger and a replay buffer of ``steps`` of its policy's own transitions
    on its task's training footage (:func:`fill_buffer`, seed 0): ready to ``train``."""
    model = load_saved_model(path)
    model.set_logger(Logger(folder=None, output_formats=[]))
    fill_buffer(model, task_of(path), steps, seed=0)
    return model


def fresh_buffer_parser(description: str | None, fill: int, updates: int) -> argparse.ArgumentParser:
    """A probe's command line for :func:`with_fresh_buffer`: the saved models, ``--fill`` and ``--updates``."""
    parser = saved_models_parser(description)
    parser.add_argument("--fill", type=int, default=fill, help="transitions in the fresh replay buffer")
    parser.add_argument("--updates", type=int, default=updates)
    return parser


def held_out_observations(task: str, n: int = 200) -> th.Tensor:
    env = gym.make(task, split="eval", **PIXEL_ENV[task])
    obs, _ = env.reset(seed=123)
    env.action_space.seed(123)
    frames = []
    for _ in range(n):
        frames.append(obs)
        obs, *_ = env.step(env.action_space.sample())
    return th.as_tensor(np.stack(frames))


def actor_view(model, observations: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """(the actor's input, its deterministic action) on ``observations``."""
    with th.no_grad():
        trunk, z = model.policy.trunk_and_embed(observations)
        features = model.policy.actor_features(trunk, z)
        mean = model.actor.dist_params_from_features(features)[0]
        return features, th.tanh(mean.float())  # the deterministic action of the squashed Gaussian


def main() -> None:
    args = fresh_buffer_parser(__doc__, fill=3000, updates=20).parse_args()
    th.set_num_threads(1)
    print(
        "| model | return mean over steps | std | min | max | mean abs change of the action per step "
        "| relative change of the actor's input per step |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for path in args.models:
        label, task = path.parent.name, task_of(path)
        observations = held_out_observations(task)
        model = with_fresh_buffer(path, args.fill)
        env = gym.make(task, split="eval", **PIXEL_ENV[task])
        returns, action_moves, input_moves = [evaluate(model, env, 10, 10_000)], [], []
        before = actor_view(model, observations)
        for _ in range(args.updates):
            model.train(gradient_steps=1, batch_size=model.batch_size)
            after = actor_view(model, observations)
            action_moves.append(float((after[1] - before[1]).abs().mean()))
            input_moves.append(
                float((after[0] - before[0]).norm(dim=1).mean() / before[0].norm(dim=1).mean())
            )
            returns.append(evaluate(model, env, 10, 10_000))
            before = after
        r = np.array(returns)
        print(
            f"| {label} seed {path.stem.removeprefix('seed')} | {r.mean():.1f} | {r.std():.1f} | {r.min():.1f} "
            f"| {r.max():.1f} | {np.mean(action_moves):.4f} | {np.mean(input_moves):.4f} |",
            flush=True,
        )
        print("  returns:", ", ".join(f"{x:.0f}" for x in r), flush=True)


if __name__ == "__main__":
    main()
