"""Shared test fixtures: tiny envs so structural tests stay fast."""

from __future__ import annotations

import importlib
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest
import torch

# Tiny networks gain nothing from intra-op threads, and on a busy 2-core machine the spinning
# threads cost several times the work itself.
torch.set_num_threads(1)


class TinyImageEnv(gym.Env):
    """A cheap channel-first image env: the image brightness encodes a 1-D position the agent moves.

    Reward is minus the distance to the centre, so it is learnable; episodes truncate at ``horizon``.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 - as gymnasium.Env declares it

    def __init__(self, size: int = 16, channels: int = 9, horizon: int = 20, reward_fn=None):
        self.observation_space = gym.spaces.Box(0, 255, (channels, size, size), np.uint8)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.horizon, self.reward_fn = horizon, reward_fn
        self._pos, self._t = 0.0, 0

    def _obs(self) -> np.ndarray:
        value = np.uint8(np.clip(127.5 * (self._pos + 1.0), 0, 255))
        obs = np.full(self.observation_space.shape, value, np.uint8)
        obs[:, 0, 0] = self._t % 256
        return obs

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._pos, self._t = float(self.np_random.uniform(-1, 1)), 0
        return self._obs(), {}

    def step(self, action):
        self._pos = float(np.clip(self._pos + 0.2 * float(action[0]), -1, 1))
        self._t += 1
        reward = -abs(self._pos) if self.reward_fn is None else self.reward_fn(self._t)
        return self._obs(), reward, False, self._t >= self.horizon, {}


@pytest.fixture
def tiny_image_env():
    return TinyImageEnv()


@pytest.fixture(autouse=True)
def _seed_torch():
    torch.manual_seed(0)
    np.random.seed(0)


# Small networks for structural tests: the paper's layout, tiny widths.
TINY_CNN_KWARGS = dict(
    net_arch=[32, 32],
    features_extractor_kwargs=dict(features_dim=8, channels=4),
)


def check_env_strictly(env: gym.Env) -> None:
    """Gymnasium's and SB3's env checkers on ``env.unwrapped``, a checker warning counting as a failure."""
    import warnings

    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)


@pytest.fixture
def benchmark_module(monkeypatch):
    """``benchmark_module(name)`` imports ``benchmarks/<name>.py``, with benchmarks/ on the path for the
    test's duration (the probes import bench_learning by name)."""
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "benchmarks"))
    return importlib.import_module
