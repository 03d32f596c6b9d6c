"""Probe: how much of a state task's reward spread is the action's, which the reward head r_psi(z) cannot see.

The reward head of App. B.1.2 reads the embedding of s only, so ``sigma_r(s)^2`` estimates the variance
of the reward given s over the actions taken there (and the environment's noise): the variance of the
paper's ``r_s^pi`` (Sec. 4), which Eq. 11 subtracts. This probe measures it directly with MuJoCo's state
restore: at states visited by uniform random actions it replays ``--actions`` uniform random actions
from the same state and reports the std of their rewards, beside the std over states of the mean
reward. Where the first is larger, most reward-corrected targets of Eq. 15 are <= 0 on the random
policy's data (docs/learning.md section 1i, Reacher).

    python benchmarks/probe_reward_noise.py --tasks Reacher-v5 InvertedPendulum-v5 Pendulum-v1
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np


def state_restorer(env: gym.Env):
    """(save, restore) of the simulator's state for the MuJoCo tasks and classic-control Pendulum."""
    base = env.unwrapped
    if hasattr(base, "set_state"):  # MuJoCo
        return (lambda: (base.data.qpos.copy(), base.data.qvel.copy())), (lambda s: base.set_state(*s))
    return (lambda: base.state.copy()), (lambda s: setattr(base, "state", s.copy()))


def reward_spread(task: str, states: int, actions: int, seed: int) -> tuple[float, float]:
    """(median over states of the reward std over random actions, std over states of the mean reward)."""
    env = gym.make(task).unwrapped
    save, restore = state_restorer(env)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    spread, means = [], []
    for t in range(states):
        if t % 50 == 0:
            env.reset(seed=seed + t)
        state = save()
        rewards = []
        for _ in range(actions):
            restore(state)
            rewards.append(float(env.step(env.action_space.sample())[1]))
        spread.append(np.std(rewards))
        means.append(np.mean(rewards))
        restore(state)
        env.step(env.action_space.sample())
    return float(np.median(spread)), float(np.std(means))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--tasks", nargs="+", default=["Reacher-v5", "InvertedPendulum-v5", "Pendulum-v1"])
    parser.add_argument("--states", type=int, default=300)
    parser.add_argument("--actions", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| task | reward std over actions at a state (median) | std over states of the mean reward |")
    print("| --- | --- | --- |")
    for task in args.tasks:
        over_actions, over_states = reward_spread(task, args.states, args.actions, args.seed)
        print(f"| {task} | {over_actions:.3f} | {over_states:.3f} |")


if __name__ == "__main__":
    main()
