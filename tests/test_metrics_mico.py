"""MICo (Theorem 3.3, Eq. 3), shift-MICo (Def. 4.1), Theorem 4.3, Lemma 4.4 and Eq. 11."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sb3_rap.metrics import (
    FiniteMDP,
    expected_abs_reward_gap,
    mico_metric,
    random_mdp,
    shift_mico_metric,
)

mdps = dict(
    seed=st.integers(0, 2**32 - 1),
    n_states=st.integers(1, 5),
    n_actions=st.integers(1, 4),
    gamma=st.floats(0.0, 0.95),
)


def switch_mdp(gamma=0.5):
    """Actions stay / switch, uniform policy, R = [[1, 0], [0, 0]]: from either state the
    next-state pair (s'_i, s'_j) is uniform over the four pairs."""
    P = np.array([[[1.0, 0], [0, 1]], [[0, 1.0], [1, 0]]])
    return FiniteMDP(P, np.array([[1.0, 0], [0, 0]]), np.full((2, 2), 0.5), gamma)


def test_mico_hand_computed_uniform_transitions():
    # one action; s0 pays 1, s1 pays 0; both go to s0 or s1 with probability 1/2. With
    # m = (d00 + 2 d01 + d11) / 4: d00 = d11 = gamma m, d01 = 1 + gamma m, m = 1 / (2 (1 - gamma)).
    # At gamma = 1/2: d00 = d11 = 1/2, d01 = 3/2 (pi-bisimulation would give 0 and 1).
    P = np.full((2, 1, 2), 0.5)
    mdp = FiniteMDP(P, np.array([[1.0], [0.0]]), np.ones((2, 1)), 0.5)
    np.testing.assert_allclose(mico_metric(mdp).distance, [[0.5, 1.5], [1.5, 0.5]], atol=1e-7)
    np.testing.assert_allclose(shift_mico_metric(mdp).distance, [[0.5, 1.5], [1.5, 0.5]], atol=1e-7)


def test_switch_mdp_hand_computed():
    # MICo: |E r_i - E r_j| = 0.5 off the diagonal; m = (d00 + 2 d01 + d11) / 4 = gamma m + 1/4,
    # m = 1/2 at gamma = 1/2: d00 = d11 = 1/4, d01 = 3/4.
    np.testing.assert_allclose(mico_metric(switch_mdp()).distance, [[0.25, 0.75], [0.75, 0.25]], atol=1e-7)
    # shift-MICo: E|r_i - r_j| = 1/2 for (0,0) and (0,1), 0 for (1,1); m = 3/8 + gamma m = 3/4:
    # d00 = d01 = 1/2 + 3/8, d11 = 3/8
    np.testing.assert_allclose(
        shift_mico_metric(switch_mdp()).distance, [[0.875, 0.875], [0.875, 0.375]], atol=1e-7
    )


def test_lemma_4_4_one_state():
    # one state, rewards 0 / 1 under a uniform policy: E|r - r'| = 1/2, shift d = 0.5 / (1 - gamma),
    # while MICo's self-distance is |E r - E r| = 0
    mdp = FiniteMDP(np.ones((1, 2, 1)), np.array([[0.0, 1.0]]), np.full((1, 2), 0.5), 0.5)
    assert shift_mico_metric(mdp).distance[0, 0] == pytest.approx(1.0)
    assert mico_metric(mdp).distance[0, 0] == pytest.approx(0.0)


@settings(max_examples=50, deadline=None)
@given(**mdps)
def test_mico_matches_the_lifted_mdp_linear_solve(seed, n_states, n_actions, gamma):
    # Lemma A.2: d_M is the value of the lifted MDP on S x S, vec(d) = (I - gamma P_pi (x) P_pi)^-1 vec(c)
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma)
    cost = np.abs(mdp.r_pi[:, None] - mdp.r_pi[None, :]).ravel()
    lifted = np.linalg.solve(np.eye(n_states**2) - gamma * np.kron(mdp.P_pi, mdp.P_pi), cost)
    np.testing.assert_allclose(mico_metric(mdp, tol=1e-10).distance.ravel(), lifted, atol=1e-9)
    shift_cost = expected_abs_reward_gap(mdp).ravel()
    shift = np.linalg.solve(np.eye(n_states**2) - gamma * np.kron(mdp.P_pi, mdp.P_pi), shift_cost)
    np.testing.assert_allclose(shift_mico_metric(mdp, tol=1e-10).distance.ravel(), shift, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(**mdps, reward_std=st.sampled_from([0.0, 0.5]))
def test_theorem_4_3(seed, n_states, n_actions, gamma, reward_std):
    # |V_i - V_j| <= d_M <= d_shift (Eq. 8)
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma, reward_std=reward_std)
    v = mdp.value()
    d_mico, d_shift = mico_metric(mdp).distance, shift_mico_metric(mdp).distance
    assert (np.abs(v[:, None] - v[None, :]) <= d_mico + 1e-7).all()
    assert (d_mico <= d_shift + 1e-7).all()


@settings(max_examples=50, deadline=None)
@given(**mdps)
def test_lemma_4_4(seed, n_states, n_actions, gamma):
    rng = np.random.default_rng(seed)
    mdp = random_mdp(rng, n_states, n_actions + 1, gamma, deterministic=True)
    # stochastic policy (Dirichlet, full support) and rewards that vary with the action: > 0
    assert (np.diag(expected_abs_reward_gap(mdp)) > 0).all()
    assert (np.diag(shift_mico_metric(mdp).distance) > 0).all()
    # deterministic policy: the self reward gap is 0, and with deterministic transitions the
    # whole self-distance
    greedy = np.eye(mdp.n_actions)[rng.integers(mdp.n_actions, size=n_states)]
    mdp_det = FiniteMDP(mdp.P, mdp.R, greedy, gamma)
    np.testing.assert_allclose(np.diag(expected_abs_reward_gap(mdp_det)), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.diag(shift_mico_metric(mdp_det).distance), 0.0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_eq_11_exact(seed):
    # E(r_i - r_j)^2 - Var r_i - Var r_j = (E r_i - E r_j)^2, enumerating independent action draws
    mdp = random_mdp(np.random.default_rng(seed), 2, 3, 0.9)
    (r_i, r_j), (p_i, p_j) = mdp.R, mdp.pi
    second_moment = np.einsum("a,b,ab->", p_i, p_j, (r_i[:, None] - r_j[None, :]) ** 2)
    var_i, var_j = p_i @ r_i**2 - (p_i @ r_i) ** 2, p_j @ r_j**2 - (p_j @ r_j) ** 2
    assert second_moment - var_i - var_j == pytest.approx((p_i @ r_i - p_j @ r_j) ** 2, abs=1e-12)
    np.testing.assert_allclose(mdp.reward_variance(), [var_i, var_j], atol=1e-12)


def test_eq_11_monte_carlo_with_reward_noise():
    mdp = random_mdp(np.random.default_rng(3), 2, 3, 0.9, reward_std=0.7)
    rng = np.random.default_rng(4)
    n = 400_000
    actions = [rng.choice(3, n, p=mdp.pi[s]) for s in (0, 1)]
    r_i, r_j = (mdp.R[s, a] + 0.7 * rng.standard_normal(n) for s, a in zip((0, 1), actions))
    sq = (r_i - r_j) ** 2
    var_i, var_j = mdp.reward_variance()
    estimate = sq.mean() - var_i - var_j
    assert estimate == pytest.approx((mdp.r_pi[0] - mdp.r_pi[1]) ** 2, abs=5 * sq.std() / np.sqrt(n))
    # and the shift-MICo reward term, E|r_i - r_j| with the noise, by its folded-normal closed form
    gap = np.abs(r_i - r_j)
    assert gap.mean() == pytest.approx(expected_abs_reward_gap(mdp)[0, 1], abs=5 * gap.std() / np.sqrt(n))
