"""FiniteMDP: validation, V^pi, reward variance, sampling."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sb3_rap.metrics import FiniteMDP, chain_world, grid_world, random_mdp


def two_state(p0=0.5, gamma=0.5):
    """One action; s0 pays 1 and stays with p0 (else goes to s1); s1 pays 0 and is absorbing."""
    P = np.array([[[p0, 1 - p0]], [[0.0, 1.0]]])
    return FiniteMDP(P, np.array([[1.0], [0.0]]), np.ones((2, 1)), gamma)


def test_value_hand_computed():
    # V1 = 0, V0 = 1 + gamma * p0 * V0  =>  V0 = 1 / (1 - gamma p0) = 4/3 at gamma = p0 = 1/2
    np.testing.assert_allclose(two_state().value(), [4 / 3, 0.0], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_states=st.integers(1, 6),
    n_actions=st.integers(1, 4),
    gamma=st.floats(0, 0.99),
)
def test_value_solves_bellman_equation(seed, n_states, n_actions, gamma):
    mdp = random_mdp(np.random.default_rng(seed), n_states, n_actions, gamma)
    v = mdp.value()
    np.testing.assert_allclose(v, mdp.r_pi + gamma * mdp.P_pi @ v, atol=1e-9)


def test_reward_variance_is_total_variance():
    # one state, rewards 0 / 2 with noise variances 1 / 3: Var_a(R) + E_a[var] = 1 + 2
    R, pi, var = np.array([[0.0, 2.0]]), np.array([[0.5, 0.5]]), np.array([[1.0, 3.0]])
    mdp = FiniteMDP(np.ones((1, 2, 1)), R, pi, 0.9, reward_var=var)
    np.testing.assert_allclose(mdp.reward_variance(), [3.0])


def test_sample_matches_the_model():
    mdp = random_mdp(np.random.default_rng(0), 3, 2, 0.9, reward_std=0.5)
    n = 200_000
    t = mdp.sample(n, np.random.default_rng(1))
    s, a = 1, 0
    sa = (t.states == s) & (t.actions == a)
    # frequencies within ~5 standard errors of the model's probabilities
    np.testing.assert_allclose(np.mean(t.states == s), 1 / 3, atol=5 * np.sqrt(1 / 3 * 2 / 3 / n))
    np.testing.assert_allclose(np.mean(t.actions[t.states == s] == a), mdp.pi[s, a], atol=0.01)
    next_freq = np.bincount(t.next_states[sa], minlength=3) / sa.sum()
    np.testing.assert_allclose(next_freq, mdp.P[s, a], atol=0.015)
    np.testing.assert_allclose(t.rewards[sa].mean(), mdp.R[s, a], atol=0.015)
    np.testing.assert_allclose(t.rewards[sa].var(), 0.25, atol=0.015)


def test_is_deterministic():
    assert grid_world().is_deterministic and chain_world().is_deterministic
    assert not two_state().is_deterministic


P_OK = np.array([[[1.0, 0.0]], [[0.5, 0.5]]])
R_OK = np.zeros((2, 1))
PI_OK = np.ones((2, 1))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            dict(P=np.array([[[0.7, 0.7]], [[0.5, 0.5]]])),
            r"P\[s, a, :\] must sum to 1 .* index \(0, 0\) it sums to 1.4.*Normalise",
        ),
        (dict(P=np.array([[[1.5, -0.5]], [[0.5, 0.5]]])), r"negative probability at index \(0, 0\)"),
        (dict(gamma=1.0), r"gamma must lie in \[0, 1\)"),
        (dict(gamma=-0.1), r"gamma must lie in \[0, 1\)"),
        (dict(P=np.ones((2, 1, 3)) / 3), r"shape \(S, A, S\)"),
        (dict(P=np.ones((2, 2))), r"P must be a 3-d array"),
        (dict(R=np.zeros((2, 2))), r"R must have shape \(S, A\) = \(2, 1\)"),
        (dict(pi=np.full((2, 1), 0.5)), r"pi\[s, :\] must sum to 1 .* index \(0,\)"),
        (dict(R=np.array([[np.nan], [0.0]])), r"R contains NaN or inf at index \(0, 0\)"),
        (dict(reward_var=-np.ones((2, 1))), r"reward_var must be >= 0"),
        (dict(reward_var=np.ones((2, 2))), r"reward_var must have the shape of R"),
        (dict(features=np.zeros((3, 1))), r"one row per state \(2\)"),
        (dict(features=np.zeros((2, 1))), r"features of states 0 and 1 coincide"),
    ],
)
def test_validation_names_the_problem(kwargs, message):
    args = {**dict(P=P_OK, R=R_OK, pi=PI_OK, gamma=0.9), **kwargs}
    with pytest.raises(ValueError, match=message):
        FiniteMDP(**args)
