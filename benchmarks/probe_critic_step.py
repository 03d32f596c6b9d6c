"""Probe: how far one gradient step moves a trained pixel critic's Q, and through which part.

Section 1ae's candidate (docs/learning.md): Adam moves each weight of the first Q layer by about the
learning rate whatever its gradient, so the change of the critic's output per step grows with the norm of
the embedding it reads. This probe loads models a ``bench_learning.py pixels`` grid saved (with their
optimisers), fills a fresh replay buffer (:func:`probe_policy_churn.with_fresh_buffer`), then makes
``--updates`` gradient steps one at a time. After each it measures, on fixed held-out observations and
the actions of the policy before the step, the mean absolute change of the clipped double Q, split into
the Q-heads' part ``Q(z; heads after) - Q(z; heads before)`` and the encoder's ``Q(z after; heads after) -
Q(z; heads after)``, beside the embedding's ``||z||^2``.

    python benchmarks/probe_critic_step.py results/bench_learning/plain_bf16/runs/*/*/seed2[34].zip
"""

from __future__ import annotations

import copy

import numpy as np
import torch as th

from bench_learning import saved_models_parser, task_of
from probe_policy_churn import actor_view, held_out_observations, with_fresh_buffer


def q_parts(model, observations: th.Tensor, actions: th.Tensor, z: th.Tensor, heads) -> tuple[float, float]:
    """After one step: (mean |Q change| through the heads at the old z, through the encoder's new z)."""
    policy = model.policy
    with th.no_grad():
        q_old = policy.min_q(heads, z, actions)
        q_heads = policy.min_q(model.critic, z, actions)
        q_new = policy.min_q(model.critic, policy.embed(observations).float(), actions)
    return float((q_heads - q_old).abs().mean()), float((q_new - q_heads).abs().mean())


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--fill", type=int, default=1000, help="transitions in the fresh replay buffer")
    parser.add_argument("--updates", type=int, default=20)
    args = parser.parse_args()
    th.set_num_threads(1)
    print("| model | `\\|\\|z\\|\\|^2` | Q's spread over states | mean \\|dQ\\| per step, heads | encoder |")
    print("| --- | --- | --- | --- | --- |")
    for path in args.models:
        observations = held_out_observations(task_of(path))
        th.manual_seed(0)  # the fill's stochastic actions and the updates' draws: one stream for every model
        model = with_fresh_buffer(path, args.fill)
        model.set_random_seed(0)
        heads_moves, encoder_moves = [], []
        for _ in range(args.updates):
            actions = actor_view(model, observations)[1]
            with th.no_grad():
                z = model.policy.embed(observations).float()
                spread = float(model.policy.min_q(model.critic, z, actions).std())
            heads = copy.deepcopy(model.critic)
            model.train(gradient_steps=1, batch_size=model.batch_size)
            heads_move, encoder_move = q_parts(model, observations, actions, z, heads)
            heads_moves.append(heads_move)
            encoder_moves.append(encoder_move)
        print(
            f"| {path.parent.name} seed {path.stem.removeprefix('seed')} | {float(z.pow(2).sum(1).mean()):.1f} "
            f"| {spread:.1f} | {np.mean(heads_moves):.3f} | {np.mean(encoder_moves):.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
