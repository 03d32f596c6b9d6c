"""The env conventions as code: PixelEnv (the base of every env family) and FrameStacker."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_rap.envs.carla import CarlaEnv
from sb3_rap.envs.dmc import DMCEnv
from sb3_rap.envs.frame_stack import FrameStacker
from sb3_rap.envs.highway import HighwayPixelsEnv
from sb3_rap.envs.pendulum import PixelPendulumEnv
from sb3_rap.envs.pixel_env import PixelEnv
from sb3_rap.envs.robosuite import RobosuiteEnv


@pytest.mark.parametrize("env_class", [DMCEnv, PixelPendulumEnv, RobosuiteEnv, HighwayPixelsEnv, CarlaEnv])
def test_every_env_family_keeps_the_conventions_of_pixel_env(env_class):
    assert issubclass(env_class, PixelEnv)
    assert env_class.render is PixelEnv.render and env_class.metadata["render_modes"] == ["rgb_array"]


def test_rescale_maps_minus_one_to_one_onto_the_bounds_by_hand():
    low, high = np.array([0.0, 0.0, -2.0, -2.0]), np.array([2.0, 4.0, 2.0, 2.0])
    action = np.array([-1.0, 0.0, 1.0, 3.0])  # 3 is clipped to 1
    assert PixelEnv.rescale(action, low, high).tolist() == [0.0, 2.0, 2.0, 2.0]


def test_episode_steps_and_fps_by_hand():
    assert PixelEnv.steps_of(1000, 8) == 125 and PixelEnv.steps_of(1000, 3) == 334  # the last step cut short
    assert PixelEnv.fps_of(0.01, 4) == 25


class _Env(PixelEnv):
    def __init__(self, split: str) -> None:
        self._set_up(
            split=split,
            render_mode="rgb_array",
            frame_stack=2,
            frame_shape=(4, 5),
            action_shape=(3,),
            action_repeat=2,
            max_episode_steps=10,
            render_fps=7,
        )


def test_set_up_and_reseed():
    env = _Env("train")
    assert env.observation_space.shape == (6, 4, 5) and env.action_space.shape == (3,)
    assert (env.action_repeat, env.max_episode_steps, env.metadata["render_fps"]) == (2, 10, 7)
    env._stack.reset(np.full((4, 5, 3), 9, np.uint8))
    assert env.render().shape == (4, 5, 3) and env.render().max() == 9
    streams = {}
    for split in ("train", "eval"):
        env = _Env(split)
        env.reset(seed=0)
        assert isinstance(env._reseed(0), int)  # a seeded reset: a simulator seed and a new stream
        streams[split] = env._rng.random()
        env.reset(seed=None)
        assert env._reseed(None) is None  # an unseeded one keeps the stream
    assert streams["train"] != streams["eval"]  # the same seed, distinct streams per split


def test_frame_stacker_takes_the_frame_channels():
    stacker = FrameStacker(2, 4, 5, channels=1)
    assert stacker.space.shape == (2, 4, 5)
    first, second = np.zeros((4, 5, 1), np.uint8), np.ones((4, 5, 1), np.uint8)
    stacker.reset(first)
    assert stacker.push(second)[:, 0, 0].tolist() == [0, 1]  # oldest first
