"""MICo (Castro et al. 2021; paper Theorem 3.3) and the "shift" MICo that sampled-reward losses
converge to (Definition 4.1, Lemma 4.2)."""

from __future__ import annotations

import numpy as np
from scipy.special import erf

from sb3_rap.metrics.mdp import FiniteMDP
from sb3_rap.metrics.solvers import FixedPointResult, Operator, fixed_point


def expected_abs_reward_gap(mdp: FiniteMDP) -> np.ndarray:
    """``E_{a_i ~ pi, a_j ~ pi} |r_i - r_j|`` for independent action draws (and reward noise), (S, S).

    With Gaussian noise, ``r_i - r_j ~ N(m, v)`` given the actions, ``m = R[i, a_i] - R[j, a_j]``,
    ``v = reward_var[i, a_i] + reward_var[j, a_j]``, and ``E|r_i - r_j|`` is the folded-normal mean
    ``sqrt(2 v / pi) exp(-m^2 / 2v) + m erf(m / sqrt(2 v))`` (``|m|`` when v = 0).

    :param mdp: the finite MDP and its policy
    """
    m = mdp.R[:, :, None, None] - mdp.R[None, None, :, :]  # [i, a_i, j, a_j]
    v = mdp.reward_var[:, :, None, None] + mdp.reward_var[None, None, :, :]
    safe_v = np.where(v > 0, v, 1.0)
    folded = np.sqrt(2 * safe_v / np.pi) * np.exp(-(m**2) / (2 * safe_v)) + m * erf(m / np.sqrt(2 * safe_v))
    gap = np.where(v > 0, folded, np.abs(m))
    # Def. 4.1's reward term E_{a_i, a_j ~ pi} |r_i - r_j|
    return np.einsum("ia,jb,iajb->ij", mdp.pi, mdp.pi, gap)


def mico_operator(mdp: FiniteMDP) -> Operator:
    """F_M^pi of the given MDP, acting on (S, S) arrays.

    :param mdp: the finite MDP and its policy
    """
    r_gap = np.abs(mdp.r_pi[:, None] - mdp.r_pi[None, :])
    P_pi = mdp.P_pi

    def operator(d: np.ndarray) -> np.ndarray:
        # Eq. 3: |E_a r_i - E_a r_j| + gamma * E_{s'_i ~ P_i^pi, s'_j ~ P_j^pi} d(s'_i, s'_j)
        return r_gap + mdp.gamma * P_pi @ d @ P_pi.T

    return operator


def shift_mico_operator(mdp: FiniteMDP) -> Operator:
    """The shift-MICo operator of the given MDP, acting on (S, S) arrays.

    :param mdp: the finite MDP and its policy
    """
    r_gap = expected_abs_reward_gap(mdp)
    P_pi = mdp.P_pi

    def operator(d: np.ndarray) -> np.ndarray:
        # Def. 4.1: E_{a_i, a_j ~ pi} |r_i - r_j| + gamma * E_{s'_i ~ P_i^pi, s'_j ~ P_j^pi} d(s'_i, s'_j)
        return r_gap + mdp.gamma * P_pi @ d @ P_pi.T

    return operator


def mico_metric(mdp: FiniteMDP, tol: float = 1e-8, max_iter: int = 100_000) -> FixedPointResult:
    """The MICo distance d_M^pi, fixed point of Eq. 3 (Theorem 3.3), iterated from zero.

    Bounds value differences (Theorem 3.4); its self-distance is non-zero when P^pi is stochastic
    (the Lukaszyk-Karmowski term, Sec. 4.2).

    :param mdp: the finite MDP and its policy
    :param tol: sup-norm accuracy of the returned distance
    :param max_iter: iteration cap
    """
    return fixed_point(mico_operator(mdp), mdp.gamma, mdp.n_states, tol, max_iter)


def shift_mico_metric(mdp: FiniteMDP, tol: float = 1e-8, max_iter: int = 100_000) -> FixedPointResult:
    """The shift-MICo distance, fixed point of Definition 4.1 (Lemma 4.2), iterated from zero.

    ``|V_i - V_j| <= d_M <= d_shift`` (Theorem 4.3); its self-distance is positive when the
    policy is stochastic and the reward depends on the action (Lemma 4.4), or the reward is noisy.

    :param mdp: the finite MDP and its policy
    :param tol: sup-norm accuracy of the returned distance
    :param max_iter: iteration cap
    """
    return fixed_point(shift_mico_operator(mdp), mdp.gamma, mdp.n_states, tol, max_iter)
