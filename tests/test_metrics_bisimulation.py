"""pi-bisimulation (Theorem 3.1, Eq. 1): W1, hand-computed fixed points, bisimilar states, Theorem 3.2."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import wasserstein_distance

from sb3_rap.metrics import (
    FiniteMDP,
    bisimulation_metric,
    bisimulation_operator,
    grid_world,
    mico_metric,
    random_mdp,
    wasserstein1,
)

mdps = dict(
    seed=st.integers(0, 2**32 - 1),
    n_states=st.integers(2, 4),
    n_actions=st.integers(1, 3),
    gamma=st.floats(0.0, 0.9),
)


def test_wasserstein1_hand_computed():
    # states on a line at 0, 1, 2: move all mass from 0 to half at 1 and half at 2
    cost = np.abs(np.arange(3)[:, None] - np.arange(3)[None, :]).astype(float)
    assert wasserstein1(np.array([1.0, 0, 0]), np.array([0, 0.5, 0.5]), cost) == pytest.approx(1.5)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 6))
def test_wasserstein1_matches_scipy_on_a_line(seed, n):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.normal(size=n))
    p, q = rng.dirichlet(np.ones(n)), rng.dirichlet(np.ones(n))
    cost = np.abs(x[:, None] - x[None, :])
    assert wasserstein1(p, q, cost) == pytest.approx(wasserstein_distance(x, x, p, q), abs=1e-9)


@pytest.mark.parametrize("p, q, gamma", [(0.5, 0.5, 0.5), (0.9, 0.2, 0.9), (1.0, 0.0, 0.5)])
def test_two_state_hand_computed(p, q, gamma):
    # s0 pays 1, s1 pays 0; P(s0 | s0) = p, P(s0 | s1) = q. W1(d)(P_0, P_1) = |p - q| d01, so
    # d01 = 1 + gamma |p - q| d01  =>  d01 = 1 / (1 - gamma |p - q|)
    P = np.array([[[p, 1 - p]], [[q, 1 - q]]])
    mdp = FiniteMDP(P, np.array([[1.0], [0.0]]), np.ones((2, 1)), gamma)
    d01 = 1 / (1 - gamma * abs(p - q))
    np.testing.assert_allclose(bisimulation_metric(mdp).distance, [[0.0, d01], [d01, 0.0]], atol=1e-7)


def test_switch_mdp_hand_computed():
    # two actions: stay / switch, uniform policy, R = [[1, 0], [0, 0]]: both states have
    # P^pi = (1/2, 1/2), so W1 = 0 and d01 = |E r_0 - E r_1| = 0.5 = |V_0 - V_1|
    P = np.array([[[1.0, 0], [0, 1]], [[0, 1.0], [1, 0]]])
    mdp = FiniteMDP(P, np.array([[1.0, 0], [0, 0]]), np.full((2, 2), 0.5), 0.5)
    d = bisimulation_metric(mdp).distance
    np.testing.assert_allclose(d, [[0, 0.5], [0.5, 0]], atol=1e-7)
    v = mdp.value()
    assert abs(v[0] - v[1]) == pytest.approx(0.5)


def clone_state(mdp: FiniteMDP, k: int) -> FiniteMDP:
    """Add state S, a copy of state k; the mass entering k is split evenly between k and S."""
    n = mdp.n_states
    P = np.concatenate([mdp.P, mdp.P[k : k + 1]], axis=0)
    P = np.concatenate([P, P[:, :, k : k + 1] / 2], axis=2)
    P[:, :, k] /= 2
    grow = lambda x: np.concatenate([x, x[k : k + 1]], axis=0)
    assert P.shape == (n + 1, mdp.n_actions, n + 1)
    return FiniteMDP(P, grow(mdp.R), grow(mdp.pi), mdp.gamma)


@settings(max_examples=40, deadline=None)
@given(**mdps)
def test_bisimilar_states_are_at_zero_distance(seed, n_states, n_actions, gamma):
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma)
    d = bisimulation_metric(mdp).distance
    d_clone = bisimulation_metric(clone_state(mdp, 0)).distance
    assert d_clone[0, n_states] == pytest.approx(0.0, abs=1e-6)
    # lumping the clone back gives the original metric
    np.testing.assert_allclose(d_clone[:n_states, :n_states], d, atol=1e-6)
    np.testing.assert_allclose(d_clone[n_states, :n_states], d[0], atol=1e-6)


def test_mirror_states_of_a_symmetric_grid_are_bisimilar():
    # the grid, its goal corner and the policy (down = right, up = left) are symmetric about the
    # diagonal, so (row, col) and (col, row) are bisimilar; MICo keeps them apart (Sec. 4.2)
    mdp = grid_world(size=3)
    mirror = np.array([col * 3 + row for row in range(3) for col in range(3)])
    off_diagonal = mirror != np.arange(9)
    np.testing.assert_allclose(bisimulation_metric(mdp).distance[np.arange(9), mirror], 0.0, atol=1e-7)
    assert (mico_metric(mdp).distance[np.arange(9), mirror][off_diagonal] > 0.1).all()


@settings(max_examples=50, deadline=None)
@given(**mdps)
def test_value_bound_and_pseudometric(seed, n_states, n_actions, gamma):
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma)
    d = bisimulation_metric(mdp).distance
    v = mdp.value()
    # Theorem 3.2 (Eq. 2)
    assert (np.abs(v[:, None] - v[None, :]) <= d + 1e-7).all()
    np.testing.assert_allclose(np.diag(d), 0.0, atol=1e-12)
    np.testing.assert_array_equal(d, d.T)
    # triangle inequality d(x, z) <= d(x, y) + d(y, z)
    assert (d[:, None, :] <= d[:, :, None] + d[None, :, :] + 1e-7).all()


@settings(max_examples=50, deadline=None)
@given(**mdps, symmetric=st.booleans())
def test_operator_is_a_gamma_contraction(seed, n_states, n_actions, gamma, symmetric):
    rng = np.random.default_rng(seed)
    mdp = random_mdp(rng, n_states, n_actions, gamma)
    d, d2 = rng.uniform(0, 5, size=(2, n_states, n_states))
    if symmetric:
        d, d2 = d + d.T, d2 + d2.T
    F = bisimulation_operator(mdp)
    assert np.abs(F(d) - F(d2)).max() <= gamma * np.abs(d - d2).max() + 1e-9
