"""The RAP distance (paper Definition 5.1, Eq. 9) on a finite MDP.

Eq. 9 measures the next states by their expectations ``E_{s' ~ P_s^a}[s']``, so states must live in
a vector space and the expectation must again be a state whose distance the iterate knows.
Supported:

(a) deterministic transitions over discrete states (no features needed): ``E[s'] = s'``;
(b) states given as feature vectors (``FiniteMDP(..., features=X)``), with transitions, stochastic
    or not, whose expected next feature vector ``sum_s' P(s'|s, a) X[s']`` equals (within ``atol``)
    the feature vector of some state of the MDP.

Not supported, with a ValueError that names the state and action: stochastic transitions without
features, and an expected next feature vector that is no state's (e.g. it falls between states).

Theorem 5.3 (``|V_i - V_j| <= d_G``) assumes ``E_{s'} V(s') = V(E[s'])``. That holds in case (a);
in case (b) it can fail (V need not be affine in the features), and so can the bound.
"""

from __future__ import annotations

import numpy as np

from sb3_rap.metrics.mdp import PROB_ATOL, FiniteMDP
from sb3_rap.metrics.solvers import FixedPointResult, Operator, fixed_point


def expected_next_states(mdp: FiniteMDP, atol: float = 1e-6) -> np.ndarray:
    """Index of the state equal to ``E_{s' ~ P_s^a}[s']`` for every (s, a), shape (S, A).

    :param mdp: the finite MDP (with ``features`` for case (b) of the module docstring)
    :param atol: largest Euclidean gap between the expected feature vector and the matched state's
    """
    if mdp.features is None:
        if not mdp.is_deterministic:
            s, a = np.argwhere(mdp.P.max(axis=2) < 1.0 - PROB_ATOL)[0]
            raise ValueError(
                f"RAP (Eq. 9) needs expected next states E[s'], but P[{s}, {a}] is stochastic and the "
                f"states have no vector representation. Pass FiniteMDP(..., features=X) whose expected "
                f"next feature vectors are states, or use deterministic transitions"
            )
        return mdp.P.argmax(axis=2)
    expected = np.einsum("sat,tn->san", mdp.P, mdp.features)
    gaps = np.linalg.norm(expected[:, :, None, :] - mdp.features[None, None, :, :], axis=-1)  # [s, a, state]
    nearest = gaps.argmin(axis=2)
    nearest_gap = np.take_along_axis(gaps, nearest[..., None], axis=2)[..., 0]
    if (nearest_gap > atol).any():
        s, a = np.argwhere(nearest_gap > atol)[0]
        raise ValueError(
            f"RAP (Eq. 9): the expected next feature vector of (s={s}, a={a}), {expected[s, a]}, is not a "
            f"state of the MDP (nearest: state {nearest[s, a]} at distance {nearest_gap[s, a]:.3g} > "
            f"atol={atol}). Only MDPs whose expected next states are states are supported"
        )
    return nearest


def rap_operator(mdp: FiniteMDP, atol: float = 1e-6) -> Operator:
    """F_G^pi of the given MDP, acting on (S, S) arrays.

    :param mdp: the finite MDP and its policy (see the module docstring for what is supported)
    :param atol: tolerance of matching expected next states to states
    """
    r_gap = np.abs(mdp.r_pi[:, None] - mdp.r_pi[None, :])
    nxt = expected_next_states(mdp, atol)
    # K[s, t] = pi(a|s) summed over the actions a whose expected next state is t
    K = np.zeros((mdp.n_states, mdp.n_states))
    np.add.at(K, (np.repeat(np.arange(mdp.n_states), mdp.n_actions), nxt.ravel()), mdp.pi.ravel())

    def operator(d: np.ndarray) -> np.ndarray:
        # Eq. 9: |E_a r_i - E_a r_j| + gamma * E_{a_i, a_j ~ pi} d(E[s'_i], E[s'_j])
        return r_gap + mdp.gamma * K @ d @ K.T

    return operator


def rap_metric(
    mdp: FiniteMDP, tol: float = 1e-8, max_iter: int = 100_000, atol: float = 1e-6
) -> FixedPointResult:
    """The RAP distance d_G^pi, fixed point of Eq. 9 (Theorem 5.2), iterated from zero.

    With deterministic transitions it equals MICo (both then average d over the same next-state
    pairs) and bounds value differences (Theorem 5.3). Its self-distance is non-zero under a
    stochastic policy.

    :param mdp: the finite MDP and its policy (see the module docstring for what is supported)
    :param tol: sup-norm accuracy of the returned distance
    :param max_iter: iteration cap
    :param atol: tolerance of matching expected next states to states
    """
    return fixed_point(rap_operator(mdp, atol), mdp.gamma, mdp.n_states, tol, max_iter)
