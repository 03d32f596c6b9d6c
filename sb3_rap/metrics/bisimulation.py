"""The pi-bisimulation metric (Castro 2020; paper Theorem 3.1), with W1 solved exactly by POT."""

from __future__ import annotations

import numpy as np
import ot

from sb3_rap.metrics.mdp import FiniteMDP
from sb3_rap.metrics.solvers import FixedPointResult, Operator, fixed_point


def wasserstein1(p: np.ndarray, q: np.ndarray, cost: np.ndarray) -> float:
    """W1(cost)(p, q): optimal transport between distributions ``p`` and ``q`` on the states with
    ground cost ``cost[x, y]``, solved as a linear program (``ot.emd2``) on their supports.

    :param p: distribution over states (S,)
    :param q: distribution over states (S,)
    :param cost: ground cost (S, S)
    """
    i, j = np.flatnonzero(p > 0), np.flatnonzero(q > 0)
    a, b = p[i] / p[i].sum(), q[j] / q[j].sum()
    sub_cost = np.ascontiguousarray(cost[np.ix_(i, j)])
    # W1 of Eq. 1: min over couplings of p and q of E cost(x, y). The marginals are normalised
    # here and the duals unused, so POT's checks of them are skipped (4x faster).
    return float(ot.emd2(a, b, sub_cost, check_marginals=False, center_dual=False))


def bisimulation_operator(mdp: FiniteMDP) -> Operator:
    """F_B^pi of the given MDP, acting on (S, S) arrays.

    Computes every pair (i, j), or only i <= j when d is symmetric (then so is F(d)).

    :param mdp: the finite MDP and its policy
    """
    r_gap = np.abs(mdp.r_pi[:, None] - mdp.r_pi[None, :])
    P_pi = mdp.P_pi
    n = mdp.n_states

    def operator(d: np.ndarray) -> np.ndarray:
        symmetric = np.array_equal(d, d.T)
        w1 = np.zeros((n, n))
        for i in range(n):
            for j in range(i if symmetric else 0, n):
                w1[i, j] = wasserstein1(P_pi[i], P_pi[j], d)
        if symmetric:
            w1 = np.triu(w1) + np.triu(w1, 1).T
        # Eq. 1: |E_a r_i - E_a r_j| + gamma * W1(d)(P_i^pi, P_j^pi)
        return r_gap + mdp.gamma * w1

    return operator


def bisimulation_metric(mdp: FiniteMDP, tol: float = 1e-8, max_iter: int = 100_000) -> FixedPointResult:
    """The pi-bisimulation metric d_B^pi, fixed point of Eq. 1 (Theorem 3.1), iterated from zero.

    It bounds value differences, ``|V(s_i) - V(s_j)| <= d_B(s_i, s_j)`` (Theorem 3.2), and is a
    pseudometric: zero on the diagonal and between bisimilar states. Each iteration solves
    S(S+1)/2 transport problems, so keep S to a few dozen states.

    :param mdp: the finite MDP and its policy
    :param tol: sup-norm accuracy of the returned distance
    :param max_iter: iteration cap
    """
    return fixed_point(bisimulation_operator(mdp), mdp.gamma, mdp.n_states, tol, max_iter)
