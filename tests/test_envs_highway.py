"""The 2D highway from pixels: real highway-env, real headless pygame rendering."""

from __future__ import annotations

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import sb3_rap.envs  # noqa: F401  (registers the ids)
from conftest import check_env_strictly

pytestmark = pytest.mark.slow


def test_registered_highway_env_passes_both_checkers():
    env = gym.make("Highway-pixels-v0")
    check_env_strictly(env)
    assert env.observation_space.shape == (9, 84, 84)
    assert env.get_wrapper_attr("action_repeat") == 1
    base = env.unwrapped._env
    assert (base.config["lanes_count"], base.config["vehicles_count"]) == (4, 50)
    assert base.config["duration"] * base.config["policy_frequency"] == 600


def test_frames_are_real_and_reproducible_under_a_seed():
    env_a = gym.make("Highway-pixels-v0", image_size=64, render_mode="rgb_array")
    env_b = gym.make("Highway-pixels-v0", image_size=64)
    for env in (env_a, env_b):
        env.action_space.seed(0)
    obs_a, _ = env_a.reset(seed=4)
    obs_b, _ = env_b.reset(seed=4)
    np.testing.assert_array_equal(obs_a, obs_b)
    for _ in range(5):
        action = env_a.action_space.sample()
        step_a, step_b = env_a.step(action), env_b.step(action)
        np.testing.assert_array_equal(step_a[0], step_b[0])
        assert step_a[1:4] == step_b[1:4]
    frame = env_a.render()
    assert frame.shape == (64, 64, 3) and frame.max() > 200 and frame.std() > 10  # lane marks on grey road
    assert not np.array_equal(env_a.reset(seed=5)[0], obs_a)  # other traffic


def test_reward_is_distance_driven_minus_a_collision_penalty():
    env = gym.make("Highway-pixels-v0", image_size=32)
    env.reset(seed=0)
    base = env.unwrapped
    for _ in range(300):
        x = base._env.vehicle.position[0]
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))  # full throttle, straight
        driven = base._env.vehicle.position[0] - x
        expected = 0.1 * driven - (10.0 if terminated else 0.0)
        assert reward == pytest.approx(expected) and driven > 0
        if terminated or truncated:
            break
    assert terminated and info["crashed"] and reward < 0  # flat out into traffic ends in a crash


def test_dummy_sdl_driver_gives_a_clear_error_not_black_frames():
    code = "import gymnasium as gym, sb3_rap.envs; gym.make('Highway-pixels-v0').reset(seed=0)"
    result = subprocess.run(
        [sys.executable, "-c", code],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "SDL_VIDEODRIVER": "dummy"},
    )
    assert result.returncode != 0 and "all-black frame" in result.stderr
