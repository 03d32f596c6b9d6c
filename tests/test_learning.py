"""Real training runs (mechanisms, not learning quality): RAPSAC on a state task and from pixels on real dm_control."""

import math

import gymnasium as gym
import pytest
import torch
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import sb3_rap.envs  # noqa: F401  (registers the ids)
from sb3_rap import RAPSAC
from sb3_rap.callbacks import MetricDiagnosticsCallback


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("mixed_precision", [False, True])
def test_rapsac_state_run_keeps_finite_losses_and_a_spread_embedding(threads, mixed_precision):
    """A short fixed run: losses finite, and phi(s) still spread in many directions (no collapse by
    the direction diagnostics). How well it learns is the learning benchmark's question
    (benchmarks/bench_learning.py), not a test's."""
    torch.set_num_threads(threads)
    try:
        model = RAPSAC(
            "MlpPolicy",
            "Pendulum-v1",
            learning_rate=1e-3,
            learning_starts=200,
            batch_size=64,
            seed=0,
            mixed_precision=mixed_precision,
            policy_kwargs=dict(net_arch=[64, 64]),
            device="cpu",
        )
        callback = MetricDiagnosticsCallback(log_freq=200, batch_size=256)
        model.learn(800, callback=callback)
    finally:
        torch.set_num_threads(1)
    for key in (
        "train/rap_loss",
        "train/reward_loss",
        "train/dynamics_loss",
        "train/critic_loss",
        "train/actor_loss",
    ):
        assert math.isfinite(model.logger.name_to_value[key]), key
    logs = callback.last
    # seen: effective rank 14-15 of 100, dimension std ~0.33, mean cosine ~0.9 (1 would be one direction)
    assert logs["effective_rank"] > 4.0, logs
    assert logs["dimension_std"] > 0.1, logs
    assert logs["mean_cosine"] < 0.99, logs


@pytest.mark.slow
def test_rapsac_short_run_from_pixels_on_distracted_dmc(tmp_path):
    kwargs = dict(image_size=48, fast_render=True)
    env = gym.make("DMC-cartpole-swingup-natural-v0", **kwargs)
    assert env.observation_space.shape == (9, 48, 48)
    model = RAPSAC(
        "CnnPolicy",
        env,
        buffer_size=2000,
        learning_starts=100,
        batch_size=32,
        seed=0,
        device="cpu",
        policy_kwargs=dict(net_arch=[64, 64], features_extractor_kwargs=dict(features_dim=32, channels=16)),
    )
    callback = MetricDiagnosticsCallback(log_freq=100)
    model.learn(300, callback=callback)
    assert callback.last["effective_rank"] > 1.5 and callback.last["mean_cosine"] < 0.999, callback.last
    for key in ("train/rap_loss", "train/reward_loss", "train/dynamics_loss", "train/critic_loss"):
        assert math.isfinite(model.logger.name_to_value[key]), key
    model.save(tmp_path / "rapsac_cartpole")
    eval_env = Monitor(gym.make("DMC-cartpole-swingup-natural-v0", split="eval", **kwargs))
    mean, _std = evaluate_policy(
        RAPSAC.load(tmp_path / "rapsac_cartpole", device="cpu"), eval_env, n_eval_episodes=1
    )
    assert math.isfinite(mean) and 0.0 <= mean <= 1000.0
