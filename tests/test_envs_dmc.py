"""DMC pixel envs: real dm_control rendering at small sizes with fast rendering."""

from __future__ import annotations

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import sb3_rap.envs  # noqa: F401  (registers the ids)
from conftest import check_env_strictly
from sb3_rap.envs.backgrounds import BACKGROUNDS, background_mask
from sb3_rap.envs.dmc import ACTION_REPEAT, PAPER_TASKS, DMCEnv
from sb3_rap.envs.registration import dmc_id

SMALL = {"image_size": 48, "fast_render": True}
DMC_IDS = [dmc_id(d, t, b) for d, t in PAPER_TASKS for b in BACKGROUNDS]


def rollout(env, seed, steps, action_seed=0):
    """Observations, rewards and infos of a seeded reset and ``steps`` random actions."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(action_seed)
    observations, rewards, infos = [obs], [], [info]
    for _ in range(steps):
        obs, reward, _, _, info = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
    return observations, rewards, infos


@pytest.mark.parametrize("env_id", DMC_IDS)
def test_registered_dmc_env_passes_both_checkers(env_id):
    env = gym.make(env_id, **SMALL)
    check_env_strictly(env)
    domain, task = env.unwrapped.domain, env.unwrapped.task
    assert env.observation_space.shape == (9, 48, 48) and env.observation_space.dtype == np.uint8
    assert env.action_space.low.min() == -1 and env.action_space.high.max() == 1
    assert env.get_wrapper_attr("action_repeat") == ACTION_REPEAT[(domain, task)]
    env.close()


@pytest.mark.parametrize("background", BACKGROUNDS)
def test_frames_are_real_and_reproducible_under_a_seed(background):
    env_a, env_b = (
        gym.make(f"DMC-cheetah-run-{background}-v0", render_mode="rgb_array", **SMALL) for _ in range(2)
    )
    obs_a, rew_a, info_a = rollout(env_a, seed=7, steps=5)
    obs_b, rew_b, info_b = rollout(env_b, seed=7, steps=5)
    for a, b in zip(obs_a, obs_b):
        np.testing.assert_array_equal(a, b)
    assert rew_a == rew_b and info_a == info_b
    frame = env_a.render()
    assert frame.shape == (48, 48, 3) and frame.std() > 10  # a real picture, not a constant
    np.testing.assert_array_equal(frame, obs_a[-1][-3:].transpose(1, 2, 0))
    assert not np.array_equal(obs_a[0][-3:], obs_a[-1][-3:])  # it moves
    assert rollout(env_a, seed=8, steps=0)[0][0].tobytes() != obs_a[0].tobytes()


def test_stack_repeats_the_reset_frame_then_shifts():
    env = DMCEnv("cartpole", "swingup", frame_stack=3, **SMALL)
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[:3], obs[3:6])
    np.testing.assert_array_equal(obs[3:6], obs[6:])
    nxt, *_ = env.step(np.ones(1))
    np.testing.assert_array_equal(nxt[:6], obs[3:])


def test_episode_is_1000_frames_ending_by_truncation():
    env = DMCEnv("cartpole", "swingup", image_size=32, fast_render=True)
    env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
        assert not terminated
        done = truncated
    assert steps == 1000 // 8 == env.max_episode_steps


def test_rewards_are_summed_over_the_repeated_frames():
    env_2 = DMCEnv("walker", "walk", action_repeat=2, **SMALL)
    env_1 = DMCEnv("walker", "walk", action_repeat=1, **SMALL)
    env_2.reset(seed=3)
    env_1.reset(seed=3)
    action = np.linspace(-1, 1, 6)
    for _ in range(4):
        obs_2, reward_2, *_ = env_2.step(action)
        _, reward_a, *_ = env_1.step(action)
        obs_1, reward_b, *_ = env_1.step(action)
        assert reward_2 == pytest.approx(reward_a + reward_b)
        np.testing.assert_array_equal(obs_2[-3:], obs_1[-3:])


def background_pixels(env, obs):
    """The newest frame's pixels where the scene itself (rendered again, undistracted) is background."""
    scene = env.physics.render(env.image_size, env.image_size, camera_id=env.camera_id)
    return obs[-3:].transpose(1, 2, 0)[background_mask(scene)]


@pytest.mark.parametrize("background", ["natural", "noise", "color"])
def test_background_changes_between_episodes_and_between_splits(background):
    env = DMCEnv("finger", "spin", background=background, **SMALL)
    first, info = env.reset(seed=0)
    first_background = background_pixels(env, first)
    names = {info["background"]}
    for _ in range(4):
        obs, info = env.reset()
        names.add(info["background"])
        pixels = background_pixels(env, obs)
        common = min(len(pixels), len(first_background))
        assert not np.array_equal(pixels[:common], first_background[:common])
    if background != "noise":
        assert len(names) > 1  # natural: clip names; color: the colour
    eval_env = DMCEnv("finger", "spin", background=background, split="eval", **SMALL)
    train_obs = [env.reset(seed=s)[0] for s in range(3)]
    eval_obs = [eval_env.reset(seed=s)[0] for s in range(3)]
    assert all(not np.array_equal(t, e) for t, e in zip(train_obs, eval_obs))


def test_natural_video_plays_one_frame_per_step_and_footage_is_disjoint():
    env = DMCEnv("cheetah", "run", background="natural", **SMALL)
    env.reset(seed=1)
    for _ in range(3):
        before = background_pixels(env, env.step(np.zeros(6))[0])
        after = background_pixels(env, env.step(np.zeros(6))[0])
        common = min(len(before), len(after))
        assert not np.array_equal(before[:common], after[:common])
    eval_env = DMCEnv("cheetah", "run", background="natural", split="eval", **SMALL)
    train_frames = {f.tobytes() for _, clip in env._background.footage for f in clip}
    eval_frames = {f.tobytes() for _, clip in eval_env._background.footage for f in clip}
    assert train_frames and eval_frames and not train_frames & eval_frames


def test_generic_id_takes_any_suite_task():
    env = gym.make("DMC-v0", domain="reacher", task="easy", background="color", **SMALL)
    obs, info = env.reset(seed=0)
    assert obs.shape == (9, 48, 48) and info["background"].startswith("color#")
    assert env.get_wrapper_attr("action_repeat") == 2
    quadruped = DMCEnv("quadruped", "walk", image_size=32, fast_render=True)
    assert quadruped.camera_id == 2


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="unknown dm_control task cheetah-fly"):
        DMCEnv("cheetah", "fly")
    with pytest.raises(ValueError, match="background must be one of"):
        DMCEnv("cheetah", "run", background="video")
    with pytest.raises(ValueError, match="split must be one of"):
        DMCEnv("cheetah", "run", split="test")


def test_missing_gl_backend_is_a_clear_error():
    code = "import sb3_rap.envs.dmc as d; d.DMCEnv('cartpole', 'swingup')"
    result = subprocess.run(
        [sys.executable, "-c", code],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "MUJOCO_GL": "no-such-backend"},
    )
    assert result.returncode != 0
    assert "GLBackendError" in result.stderr and "MUJOCO_GL=egl" in result.stderr
