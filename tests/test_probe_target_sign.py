"""The target-sign probe of the learning benchmark (`benchmarks/probe_target_sign.py`): the shares of
negative Eq. 11 targets on hand-computed values, and a checkpoint read end to end."""

import math

import pytest
import torch as th


@pytest.fixture
def probe(benchmark_module):
    return benchmark_module("probe_target_sign")


def test_target_signs_on_hand_computed_values(probe):
    rewards = th.tensor([0.0, -0.1, -5.0, -0.2])
    sigma = th.tensor([0.2, 0.2, 1.0, 0.1])
    mu = rewards + th.tensor([0.1, -0.1, 0.3, 0.0])
    # pairs (0, 1) and (1, 0): 0.01 - 0.04 - 0.04 = -0.07; (2, 3) and (3, 2): 23.04 - 1 - 0.01 = 22.03
    shares = probe.target_signs(rewards, mu, sigma, th.tensor([1, 0, 3, 2]), near=-1.0)
    assert shares["sigma"] == pytest.approx(0.375)
    assert shares["rmse"] == pytest.approx(math.sqrt(0.11 / 4))
    assert shares["negative"] == 0.5 and shares["near"] == 0.5 and shares["negative_near"] == 1.0
    assert shares["size_near"] == pytest.approx(0.07 / ((2 * 0.07 + 2 * 22.03) / 4), rel=1e-5)
    no_pair_near = probe.target_signs(rewards, mu, sigma, th.tensor([1, 0, 3, 2]), near=0.5)
    assert no_pair_near["near"] == 0.0 and math.isnan(no_pair_near["negative_near"])


def test_a_checkpoint_is_read_from_its_buffer(probe, tmp_path):
    from sb3_rap import RAPSAC
    from sb3_rap.callbacks.checkpoint import save_checkpoint

    model = RAPSAC(
        "MlpPolicy", "Pendulum-v1", learning_starts=40, batch_size=16, policy_kwargs=dict(net_arch=[8])
    )
    model.learn(60)
    save_checkpoint(model, tmp_path / "seed0")
    results = probe.probe(tmp_path / "seed0", samples=32, newest=20, near=-1.0, seed=0)
    for part in ("buffer", "newest"):
        assert 0.0 <= results[part]["negative"] <= 1.0 and results[part]["sigma"] > 0
    lines = probe.table({"seed0": results})
    assert len(lines) == 3 and lines[2].startswith("| seed0 | ")
    with pytest.raises(SystemExit, match="no complete checkpoint"):
        probe.probe(tmp_path, samples=32, newest=20, near=-1.0, seed=0)
