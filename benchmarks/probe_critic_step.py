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

from bench_learning import saved_model_name, task_of
from probe_policy_churn import actor_view, fresh_buffer_parser, held_out_observations, with_fresh_buffer


def main() -> None:
    args = fresh_buffer_parser(__doc__, fill=1000, updates=20).parse_args()
    th.set_num_threads(1)
    print("| model | `\\|\\|z\\|\\|^2` | Q's spread over states | mean \\|dQ\\| per step, heads | encoder |")
    print("| --- | --- | --- | --- | --- |")
    for path in args.models:
        observations = held_out_observations(task_of(path))
        th.manual_seed(0)  # the fill's stochastic actions and the updates' draws: one stream for every model
        model = with_fresh_buffer(path, args.fill)
        model.set_random_seed(0)
        policy = model.policy
        heads_moves, encoder_moves = [], []
        with th.no_grad():
            z_after = policy.embed(observations).float()
        for _ in range(args.updates):
            z, actions = z_after, actor_view(model, observations)[1]
            heads = copy.deepcopy(model.critic)  # the Q-heads before the step
            model.train(gradient_steps=1, batch_size=model.batch_size)
            with th.no_grad():
                z_after = policy.embed(observations).float()
                q_old = policy.min_q(heads, z, actions)
                q_heads = policy.min_q(model.critic, z, actions)  # the new heads on the old z
                q_new = policy.min_q(model.critic, z_after, actions)
            heads_moves.append(float((q_heads - q_old).abs().mean()))
            encoder_moves.append(float((q_new - q_heads).abs().mean()))
        print(  # z and Q's spread as they were before the last step
            f"| {saved_model_name(path)} | {float(z.pow(2).sum(1).mean()):.1f} | {float(q_old.std()):.1f} "
            f"| {np.mean(heads_moves):.3f} | {np.mean(encoder_moves):.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
