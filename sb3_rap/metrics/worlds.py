"""Small MDPs to run the exact metrics on: a grid world, a chain and random MDPs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sb3_rap.metrics.mdp import FiniteMDP

# Moves (row, column) of the grid actions up, down, left, right.
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))


def grid_world(
    size: int = 5,
    gamma: float = 0.9,
    action_probs: Sequence[float] = (0.1, 0.4, 0.1, 0.4),
    goal_reward: float = 1.0,
    wall_penalty: float = 0.5,
    reward_std: float = 0.0,
    goal: tuple[int, int] | None = None,
) -> FiniteMDP:
    """A ``size`` x ``size`` grid; the four actions move one cell (a move into the wall stays).

    Entering the goal pays ``goal_reward``, bumping into the wall costs ``wall_penalty``; the goal
    is absorbing with reward 0. The policy is ``action_probs`` in every cell, so it is stochastic
    and the rewards depend on the action. States are numbered ``row * size + col``, and their
    features are the coordinates (row, col).

    :param size: cells per side
    :param gamma: discount
    :param action_probs: pi(up), pi(down), pi(left), pi(right)
    :param goal_reward: reward for entering the goal
    :param wall_penalty: cost of a move into the wall
    :param reward_std: standard deviation of the Gaussian reward noise
    :param goal: goal cell (row, col); the bottom-right corner by default
    """
    goal = (size - 1, size - 1) if goal is None else goal
    n_states = size * size
    P = np.zeros((n_states, 4, n_states))
    R = np.zeros((n_states, 4))
    for row in range(size):
        for col in range(size):
            s = row * size + col
            for a, (dr, dc) in enumerate(MOVES):
                if (row, col) == goal:
                    P[s, a, s] = 1.0
                    continue
                r2, c2 = row + dr, col + dc
                bump = not (0 <= r2 < size and 0 <= c2 < size)
                if bump:
                    r2, c2 = row, col
                P[s, a, r2 * size + c2] = 1.0
                R[s, a] = goal_reward * ((r2, c2) == goal) - wall_penalty * bump
    pi = np.tile(np.asarray(action_probs, dtype=np.float64), (n_states, 1))
    features = np.array([(row, col) for row in range(size) for col in range(size)], dtype=np.float64)
    return FiniteMDP(P, R, pi, gamma, reward_var=np.full_like(R, reward_std**2), features=features)


def chain_world(
    n_states: int = 10,
    gamma: float = 0.5,
    p_right: float = 0.7,
    reward_scale: float = 1.0,
    reward_std: float | np.ndarray = 0.0,
) -> FiniteMDP:
    """States 0 .. n-1 on a line; actions left and right move one state (the ends stay put).

    A move landing on state t pays ``reward_scale * t / (n - 1)``, so the reward depends on the
    state and the action. The policy goes right with ``p_right`` everywhere. Features: the position.

    :param n_states: length of the chain
    :param gamma: discount
    :param p_right: pi(right | s) for every s
    :param reward_scale: reward of landing on the last state
    :param reward_std: standard deviation of the Gaussian reward noise: one value, or one per state
        (the noise of the rewards paid in that state)
    """
    std = np.asarray(reward_std, dtype=np.float64)
    if std.ndim not in (0, 1) or (std.ndim == 1 and std.shape != (n_states,)):
        raise ValueError(
            f"reward_std must be a number or one value per state ({n_states}), got shape {std.shape}"
        )
    P = np.zeros((n_states, 2, n_states))
    R = np.zeros((n_states, 2))
    for s in range(n_states):
        for a, move in enumerate((-1, 1)):
            t = min(max(s + move, 0), n_states - 1)
            P[s, a, t] = 1.0
            R[s, a] = reward_scale * t / (n_states - 1)
    pi = np.tile([1.0 - p_right, p_right], (n_states, 1))
    features = np.arange(n_states, dtype=np.float64)[:, None]
    reward_var = np.broadcast_to((std**2).reshape(-1, 1), R.shape).copy()
    return FiniteMDP(P, R, pi, gamma, reward_var=reward_var, features=features)


def random_mdp(
    rng: np.random.Generator,
    n_states: int,
    n_actions: int,
    gamma: float,
    deterministic: bool = False,
    reward_std: float = 0.0,
) -> FiniteMDP:
    """A random MDP: rewards uniform in [-1, 1], policy rows Dirichlet(1), transition rows
    Dirichlet(1) or (``deterministic``) a uniformly drawn next state.

    :param rng: numpy random generator
    :param n_states: S
    :param n_actions: A
    :param gamma: discount
    :param deterministic: one next state per (s, a)
    :param reward_std: standard deviation of the Gaussian reward noise
    """
    if deterministic:
        P = np.eye(n_states)[rng.integers(n_states, size=(n_states, n_actions))]
    else:
        P = rng.dirichlet(np.ones(n_states), size=(n_states, n_actions))
    R = rng.uniform(-1.0, 1.0, size=(n_states, n_actions))
    pi = rng.dirichlet(np.ones(n_actions), size=n_states)
    return FiniteMDP(P, R, pi, gamma, reward_var=np.full_like(R, reward_std**2))
