"""RAP (Definition 5.1, Eq. 9): Theorems 5.2 and 5.3, hand-computed fixed points, what is supported."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sb3_rap.metrics import (
    FiniteMDP,
    expected_next_states,
    grid_world,
    mico_metric,
    random_mdp,
    rap_metric,
    rap_operator,
)

mdps = dict(
    seed=st.integers(0, 2**32 - 1),
    n_states=st.integers(1, 6),
    n_actions=st.integers(1, 4),
    gamma=st.floats(0.0, 0.95),
)


def line_mdp(gamma=0.5):
    """States at positions 0, 1, 2 with one action: the ends are absorbing, the middle jumps to
    either end with probability 1/2 (so E[s'] = position 1, itself). Reward 1 only at state 2."""
    P = np.array([[[1.0, 0, 0]], [[0.5, 0, 0.5]], [[0, 0, 1.0]]])
    R = np.array([[0.0], [0.0], [1.0]])
    return FiniteMDP(P, R, np.ones((3, 1)), gamma, features=np.arange(3.0)[:, None])


@settings(max_examples=50, deadline=None)
@given(**mdps, deterministic=st.booleans())
def test_theorem_5_2_contraction(seed, n_states, n_actions, gamma, deterministic):
    rng = np.random.default_rng(seed)
    if deterministic:
        mdp = random_mdp(rng, n_states, n_actions, gamma, deterministic=True)
    else:  # stochastic transitions whose expected next feature is a state (case (b))
        mdp = line_mdp(gamma)
    F = rap_operator(mdp)
    d, d2 = rng.normal(scale=3.0, size=(2, mdp.n_states, mdp.n_states))
    assert np.abs(F(d) - F(d2)).max() <= gamma * np.abs(d - d2).max() + 1e-12


@settings(max_examples=50, deadline=None)
@given(**mdps)
def test_iterates_converge_geometrically(seed, n_states, n_actions, gamma):
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma, deterministic=True)
    result = rap_metric(mdp, tol=1e-10)
    h = result.history
    assert (h[1:] <= gamma * h[:-1] + 1e-12).all()
    np.testing.assert_allclose(rap_operator(mdp)(result.distance), result.distance, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(**mdps)
def test_theorem_5_3_value_bound_with_deterministic_transitions(seed, n_states, n_actions, gamma):
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma, deterministic=True)
    v = mdp.value()
    assert (np.abs(v[:, None] - v[None, :]) <= rap_metric(mdp).distance + 1e-7).all()


@settings(max_examples=50, deadline=None)
@given(**mdps)
def test_deterministic_transitions_rap_equals_mico(seed, n_states, n_actions, gamma):
    # with E[s'] = s', Eq. 9 and Eq. 3 average d over the same next-state pairs
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma, deterministic=True)
    np.testing.assert_allclose(rap_metric(mdp).distance, mico_metric(mdp).distance, atol=1e-7)


def test_switch_mdp_hand_computed():
    # stay / switch, uniform policy, R = [[1, 0], [0, 0]]: E_a r = (1/2, 0) and the next-state pair
    # is uniform over the four pairs; m = (d00 + 2 d01 + d11) / 4 = gamma m + 1/4 = 1/2 at gamma = 1/2:
    # d00 = d11 = gamma m = 1/4, d01 = 1/2 + gamma m = 3/4 (non-zero self-distance)
    P = np.array([[[1.0, 0], [0, 1]], [[0, 1.0], [1, 0]]])
    mdp = FiniteMDP(P, np.array([[1.0, 0], [0, 0]]), np.full((2, 2), 0.5), 0.5)
    np.testing.assert_allclose(rap_metric(mdp).distance, [[0.25, 0.75], [0.75, 0.25]], atol=1e-7)


def test_stochastic_transitions_through_features_hand_computed():
    # E[s'] of every state is the state itself, so d(i, j) = |r_i - r_j| + gamma d(i, j):
    # d = |r_i - r_j| / (1 - gamma) = 2 |r_i - r_j| at gamma = 1/2, zero diagonal
    mdp = line_mdp()
    np.testing.assert_array_equal(expected_next_states(mdp), [[0], [1], [2]])
    np.testing.assert_allclose(rap_metric(mdp).distance, [[0, 0, 2], [0, 0, 2], [2, 2, 0]], atol=1e-7)
    # Theorem 5.3 assumes E V(s') = V(E[s']). V = (0, 1/2, 2), and from state 1 E V(s') = 1 while
    # V(E[s']) = V(1) = 1/2: the assumption fails, and so does the bound, |V(0) - V(1)| > d(0, 1) = 0
    v = mdp.value()
    np.testing.assert_allclose(v, [0.0, 0.5, 2.0])
    assert abs(v[0] - v[1]) > rap_metric(mdp).distance[0, 1] + 0.4


def test_grid_world_features_and_indices_agree():
    # deterministic transitions: matching E[s'] to the features gives back the next state itself
    mdp = grid_world()
    np.testing.assert_array_equal(expected_next_states(mdp), mdp.P.argmax(axis=2))


def test_stochastic_transitions_without_features_raise():
    P = np.array([[[0.5, 0.5]], [[0.0, 1.0]]])
    mdp = FiniteMDP(P, np.zeros((2, 1)), np.ones((2, 1)), 0.9)
    with pytest.raises(ValueError, match=r"P\[0, 0\] is stochastic .* features=X"):
        rap_metric(mdp)


def test_expected_next_state_that_is_no_state_raises():
    # from state 0 the expected position is 0.5: between the two states
    P = np.array([[[0.5, 0.5]], [[0.0, 1.0]]])
    mdp = FiniteMDP(P, np.zeros((2, 1)), np.ones((2, 1)), 0.9, features=np.array([[0.0], [1.0]]))
    with pytest.raises(ValueError, match=r"\(s=0, a=0\), \[0.5\], is not a state .* distance 0.5"):
        rap_metric(mdp)
