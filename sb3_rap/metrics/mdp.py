"""A finite MDP under a fixed policy: the object every exact metric is computed on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Distributions may sum to 1 within this (float round-off); also the tolerance of 'deterministic'.
PROB_ATOL = 1e-6


@dataclass(frozen=True)
class Transitions:
    """Sampled transitions ``(s, a, r, s')`` as state / action indices and rewards, each of shape (B,)."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray


class FiniteMDP:
    """A finite MDP <S, A, R, P, gamma> with a policy pi (paper Sec. 3).

    Rewards are ``r = R[s, a] + noise``, the noise Gaussian with variance ``reward_var[s, a]``
    (zero by default). The metrics use the reward means, except shift-MICo, whose
    ``E|r_i - r_j|`` sees the noise, and ``reward_variance``, which is the Var[r_s] of Eq. 11
    (over the action draw and the noise) that the RAP reward head estimates.

    :param P: transition tensor ``P[s, a, s']`` (S, A, S); each ``P[s, a]`` a distribution
    :param R: reward means ``R[s, a]`` (S, A)
    :param pi: policy ``pi[s, a]`` (S, A); each row a distribution
    :param gamma: discount in [0, 1)
    :param reward_var: reward noise variance ``reward_var[s, a]`` (S, A), >= 0; None is noiseless
    :param features: state feature vectors (S, n), distinct per state; needed by RAP when
        transitions are stochastic (the expected next state E[s'] lives in this vector space)
    """

    def __init__(
        self,
        P: np.ndarray,
        R: np.ndarray,
        pi: np.ndarray,
        gamma: float,
        reward_var: np.ndarray | None = None,
        features: np.ndarray | None = None,
    ) -> None:
        self.P = _finite_array("P", P, ndim=3)
        n_states, n_actions = self.P.shape[0], self.P.shape[1]
        if self.P.shape[2] != n_states:
            raise ValueError(
                f"P must have shape (S, A, S) with P[s, a, s'] = P(s' | s, a); got {self.P.shape}: "
                f"its first and last axes must both be the number of states"
            )
        self.R = _finite_array("R", R, ndim=2)
        self.pi = _finite_array("pi", pi, ndim=2)
        for name, arr in (("R", self.R), ("pi", self.pi)):
            if arr.shape != (n_states, n_actions):
                raise ValueError(
                    f"{name} must have shape (S, A) = {(n_states, n_actions)} to match P {self.P.shape}, "
                    f"got {arr.shape}"
                )
        _check_distributions("P[s, a, :]", self.P.reshape(-1, n_states), (n_states, n_actions))
        _check_distributions("pi[s, :]", self.pi, (n_states,))
        if not 0.0 <= float(gamma) < 1.0:
            raise ValueError(f"gamma must lie in [0, 1) for the metrics to be contractions, got {gamma}")
        self.gamma = float(gamma)
        if reward_var is None:
            self.reward_var = np.zeros_like(self.R)
        else:
            self.reward_var = _finite_array("reward_var", reward_var, ndim=2)
            if self.reward_var.shape != self.R.shape:
                raise ValueError(
                    f"reward_var must have the shape of R {self.R.shape}, got {self.reward_var.shape}"
                )
            if (self.reward_var < 0).any():
                s, a = np.argwhere(self.reward_var < 0)[0]
                raise ValueError(
                    f"reward_var must be >= 0 (a variance); reward_var[{s}, {a}] = {self.reward_var[s, a]}"
                )
        self.features = None if features is None else _check_features(features, n_states)

    @property
    def n_states(self) -> int:
        return self.P.shape[0]

    @property
    def n_actions(self) -> int:
        return self.P.shape[1]

    @property
    def is_deterministic(self) -> bool:
        """Whether every ``P[s, a]`` puts all its mass on one next state."""
        return bool((self.P.max(axis=2) >= 1.0 - PROB_ATOL).all())

    @property
    def P_pi(self) -> np.ndarray:
        """State-to-state kernel under the policy, ``P_pi[s, s'] = sum_a pi(a|s) P(s'|s, a)``."""
        return np.einsum("sa,sat->st", self.pi, self.P)

    @property
    def r_pi(self) -> np.ndarray:
        """Expected reward under the policy, ``E_{a ~ pi} r_s^a`` (S,)."""
        return (self.pi * self.R).sum(axis=1)

    def reward_variance(self) -> np.ndarray:
        """Var[r_s] of Eq. 11: over ``a ~ pi(.|s)`` and the reward noise (law of total variance), (S,)."""
        second_moment = (self.pi * (self.R**2 + self.reward_var)).sum(axis=1)
        return second_moment - self.r_pi**2

    def value(self) -> np.ndarray:
        """V^pi by the linear solve ``(I - gamma P_pi) V = r_pi`` (S,)."""
        return np.linalg.solve(np.eye(self.n_states) - self.gamma * self.P_pi, self.r_pi)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Transitions:
        """Transitions with ``s`` uniform over states, ``a ~ pi(.|s)``, ``r = R[s, a] + noise``,
        ``s' ~ P(.|s, a)``.

        :param batch_size: number of transitions
        :param rng: numpy random generator
        """
        s = rng.integers(self.n_states, size=batch_size)
        a = _sample_rows(self.pi[s], rng)
        r = self.R[s, a] + np.sqrt(self.reward_var[s, a]) * rng.standard_normal(batch_size)
        s_next = _sample_rows(self.P[s, a], rng)
        return Transitions(states=s, actions=a, rewards=r, next_states=s_next)


def _sample_rows(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of ``probs`` (B, K), drawn from that row's distribution."""
    u = rng.random((probs.shape[0], 1))
    idx = (probs.cumsum(axis=1) < u).sum(axis=1)
    return np.minimum(idx, probs.shape[1] - 1)


def _finite_array(name: str, value: np.ndarray, ndim: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-d array, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or inf at index {tuple(np.argwhere(~np.isfinite(arr))[0])}")
    return arr


def _check_distributions(name: str, rows: np.ndarray, index_shape: tuple[int, ...]) -> None:
    if (rows < 0).any():
        where = np.unravel_index(int(np.argwhere(rows < 0)[0][0]), index_shape)
        raise ValueError(
            f"{name} has a negative probability at index {tuple(int(i) for i in where)} ({rows.min():.6g}); "
            f"probabilities must be >= 0"
        )
    sums = rows.sum(axis=1)
    bad = np.abs(sums - 1.0) > PROB_ATOL
    if bad.any():
        where = np.unravel_index(int(np.argmax(bad)), index_shape)
        raise ValueError(
            f"{name} must sum to 1 over its last axis; at index {tuple(int(i) for i in where)} it sums to "
            f"{sums[np.argmax(bad)]:.6g}. Normalise it, e.g. x / x.sum(axis=-1, keepdims=True)"
        )


def _check_features(features: np.ndarray, n_states: int) -> np.ndarray:
    feats = _finite_array("features", features, ndim=2)
    if feats.shape[0] != n_states:
        raise ValueError(f"features must have one row per state ({n_states}), got shape {feats.shape}")
    gaps = np.linalg.norm(feats[:, None, :] - feats[None, :, :], axis=-1) + np.eye(n_states)
    if (gaps < 1e-9).any():
        i, j = np.argwhere(gaps < 1e-9)[0]
        raise ValueError(f"features of states {i} and {j} coincide; each state needs its own feature vector")
    return feats
