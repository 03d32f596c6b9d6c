"""Real learning runs: RAPSAC from pixels on real dm_control, and a state-based sanity check."""
import math

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import sb3_rap.envs  # noqa: F401  (registers the ids)
from sb3_rap import RAPSAC


@pytest.mark.slow
def test_rapsac_learns_pendulum_clearly_better_than_random():
    def random_return():
        env = gym.make("Pendulum-v1")
        returns = []
        for episode in range(5):
            env.reset(seed=100 + episode)
            env.action_space.seed(episode)
            done, total = False, 0.0
            while not done:
                _, r, term, trunc, _ = env.step(env.action_space.sample())
                total, done = total + r, term or trunc
            returns.append(total)
        return float(np.mean(returns))

    model = RAPSAC("MlpPolicy", "Pendulum-v1", learning_rate=1e-3, learning_starts=500, seed=0,
                   policy_kwargs=dict(net_arch=[256, 256]), device="cpu")
    eval_cb = EvalCallback(Monitor(gym.make("Pendulum-v1")), eval_freq=1000, n_eval_episodes=5, verbose=0)
    model.learn(3000, callback=eval_cb)
    baseline = random_return()
    assert baseline < -1000
    assert eval_cb.best_mean_reward > -600, (eval_cb.best_mean_reward, baseline)


@pytest.mark.slow
def test_rapsac_short_run_from_pixels_on_distracted_dmc(tmp_path):
    kwargs = dict(image_size=48, fast_render=True)
    env = gym.make("DMC-cartpole-swingup-natural-v0", **kwargs)
    assert env.observation_space.shape == (9, 48, 48)
    model = RAPSAC("CnnPolicy", env, buffer_size=2000, learning_starts=100, batch_size=32, seed=0, device="cpu",
                   policy_kwargs=dict(net_arch=[64, 64], features_extractor_kwargs=dict(features_dim=32, channels=16)))
    model.learn(300)
    for key in ("train/rap_loss", "train/reward_loss", "train/dynamics_loss", "train/critic_loss"):
        assert math.isfinite(model.logger.name_to_value[key]), key
    model.save(tmp_path / "rapsac_cartpole")
    eval_env = Monitor(gym.make("DMC-cartpole-swingup-natural-v0", split="eval", **kwargs))
    mean, std = evaluate_policy(RAPSAC.load(tmp_path / "rapsac_cartpole", device="cpu"), eval_env, n_eval_episodes=1)
    assert math.isfinite(mean) and 0.0 <= mean <= 1000.0
