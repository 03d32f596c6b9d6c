"""Learned embedding distances against the exact metric."""

from functools import partial

import numpy as np
import pytest
import torch

from sb3_rap import RAPSAC
from sb3_rap.metrics import (
    chain_world,
    compare_to_exact,
    exact_benchmark_rap_objective,
    pairwise_distances,
    rap_metric,
    train_rap_encoder,
)
from sb3_rap.nn.distances import rap_distance


@pytest.fixture
def one_thread():
    """Tiny networks run fastest on one thread, and the machine's cores are shared."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def lookup(table: np.ndarray):
    """A 'distance' on one-hot embeddings that reads ``table[i, j]``."""
    t = torch.as_tensor(table)
    return lambda x, y: t[x.argmax(-1), y.argmax(-1)]


def test_compare_to_exact_on_a_perfect_and_a_shrunk_distance():
    mdp = chain_world()
    obs = np.eye(mdp.n_states, dtype=np.float32)
    exact = rap_metric(mdp).distance
    perfect = compare_to_exact(lambda o: o, obs, mdp, distance=lookup(exact))
    np.testing.assert_allclose(perfect.learned, exact)
    assert perfect.spearman == pytest.approx(1.0)
    assert perfect.violation_rate == 0.0  # Theorem 5.3: deterministic transitions
    # |V_i - V_j| / 4 breaks the bound on every pair (all values differ on this chain)
    v = mdp.value()
    shrunk = compare_to_exact(lambda o: o, obs, mdp, distance=lookup(np.abs(v[:, None] - v[None, :]) / 4))
    assert shrunk.violation_rate == 1.0


def test_compare_to_exact_reads_a_rapsac_encoder():
    model = RAPSAC(
        "MlpPolicy",
        "Pendulum-v1",
        buffer_size=10,
        learning_starts=0,
        head_hidden=8,
        angle_weight=0.3,
        policy_kwargs=dict(net_arch=[8], features_extractor_kwargs=dict(features_dim=4, hidden=(8,))),
        seed=0,
    )
    mdp = chain_world(n_states=5)
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    result = compare_to_exact(model, obs, mdp)
    with torch.no_grad():
        z = model.policy.encoder(torch.as_tensor(obs))
    np.testing.assert_allclose(result.learned, pairwise_distances(z, partial(rap_distance, k=0.3)), rtol=1e-6)
    assert result.learned[0, 1] == pytest.approx(float(rap_distance(z[0], z[1], 0.3)), rel=1e-6)


def test_compare_to_exact_errors():
    mdp = chain_world(n_states=4)
    with pytest.raises(ValueError, match=r"one observation per state \(4\), got 3"):
        compare_to_exact(lambda o: o, np.eye(3), mdp, distance=rap_distance)
    with pytest.raises(ValueError, match="pass distance="):
        compare_to_exact(lambda o: o, np.eye(4), mdp)


@pytest.mark.slow
def test_rap_loss_alone_learns_the_exact_rap_ranking(one_thread):
    # Chain of 10 one-hot states, policy right w.p. 0.7, rewards up to 20 (so exact distances,
    # ~15 on average, match the LayerNorm embedding's initial ||x||^2 + ||y||^2 = 2n = 16) with
    # noise std 2 in both the samples and the oracle. Reached: 0.960-0.964 over seeds 0-3
    # (docs/metrics.md).
    mdp = chain_world(n_states=10, gamma=0.5, p_right=0.7, reward_scale=20.0, reward_std=2.0)
    obs = np.eye(mdp.n_states, dtype=np.float32)
    distance = partial(rap_distance, k=10.0)
    untrained = compare_to_exact(train_rap_encoder(mdp, obs, steps=0), obs, mdp, distance=distance)
    encoder = train_rap_encoder(mdp, obs, steps=2000, angle_weight=10.0, seed=0)
    result = compare_to_exact(encoder, obs, mdp, distance=distance)
    assert result.spearman > 0.9 > untrained.spearman


def test_the_exact_benchmark_keeps_the_paper_plain_dynamics_head():
    # docs/learning.md section 5 was measured with it; RAPSAC's default head is residual
    objective = exact_benchmark_rap_objective(features_dim=8, n_actions=2, angle_weight=10.0, hidden=16)
    assert not objective.dynamics_head.residual and objective.angle_weight == 10.0
    assert (objective.form, objective.rap_coef) == ("square", 0.5)
    root = exact_benchmark_rap_objective(8, 2, angle_weight=10.0, hidden=16, form="root")
    assert (root.form, root.rap_coef, root.dynamics_head.residual) == ("root", 0.1, False)
    assert root.units is None  # Def. 5.4's fixed units unless asked
    fitted = exact_benchmark_rap_objective(8, 2, 10.0, 16, form="scaled_square", metric_units="fitted")
    assert fitted.units is not None and fitted.units.units().tolist() == [1.0, 10.0]  # (1, k0) before a fit
