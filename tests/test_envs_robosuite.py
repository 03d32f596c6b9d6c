"""Robosuite pixel envs: real robosuite, small images. Slow (a robosuite env takes seconds to build)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import sb3_rap.envs  # noqa: F401  (registers the ids)
from conftest import check_env_strictly
from sb3_rap.envs.registration import ROBOSUITE_TASKS, robosuite_id
from sb3_rap.envs.robosuite_randomization import SceneRandomizer
from sb3_rap.envs.splits import distraction_rng

pytestmark = pytest.mark.slow
SIZE = 48


@pytest.fixture(scope="module", params=ROBOSUITE_TASKS)
def distracted_env(request):
    env = gym.make(robosuite_id(request.param, distracted=True), image_size=SIZE, render_mode="rgb_array")
    yield env
    env.close()


@pytest.mark.parametrize("task", ROBOSUITE_TASKS)
@pytest.mark.parametrize("distracted", [False, True])
def test_registered_robosuite_env_passes_both_checkers(task, distracted):
    env = gym.make(robosuite_id(task, distracted), image_size=SIZE)
    check_env_strictly(env)
    assert env.observation_space.shape == (9, SIZE, SIZE)
    assert env.action_space.shape == ((7,) if task == "Door" else (12,))  # OSC pose per arm (+ gripper)
    assert env.get_wrapper_attr("action_repeat") == 1
    env.close()


def test_images_are_upright_real_and_reproducible(distracted_env):
    obs, _ = distracted_env.reset(seed=5)
    base = distracted_env.unwrapped
    # mujoco's own Renderer returns images top row first: an independent reference for "upright".
    visual_only = mujoco.MjvOption()
    visual_only.geomgroup[0] = 0  # robosuite hides collision geoms (group 0)
    with mujoco.Renderer(base.sim.model._model, SIZE, SIZE) as renderer:
        renderer.update_scene(base.sim.data._data, camera=base.camera, scene_option=visual_only)
        reference = renderer.render()
    frame = distracted_env.render()
    assert np.abs(frame.astype(int) - reference).mean() < 3
    assert np.abs(frame.astype(int) - reference[::-1]).mean() > 10
    assert frame.std() > 10
    # Stepping after the other renderer also checks that robosuite renders into its own GL context.
    action = np.full(distracted_env.action_space.shape, 0.5)
    steps = [distracted_env.step(action)[0] for _ in range(3)]
    again, _ = distracted_env.reset(seed=5)
    np.testing.assert_array_equal(obs, again)
    np.testing.assert_array_equal(steps[0], distracted_env.step(action)[0])


def test_scene_is_redrawn_per_episode_and_fixed_within_it(distracted_env):
    base = distracted_env.unwrapped
    randomizer = base._randomizer
    first, _ = distracted_env.reset(seed=0)
    look = randomizer.state()
    for _ in range(3):
        distracted_env.step(distracted_env.action_space.sample())
        assert all(np.array_equal(v, randomizer.state()[k]) for k, v in look.items())
    second, _ = distracted_env.reset()
    changed = [k for k, v in randomizer.state().items() if not np.array_equal(v, look[k])]
    assert set(changed) >= {"mat_rgba", "light_pos", "light_diffuse", "cam_pos", "cam_quat"}
    assert np.abs(first[-3:].astype(int) - second[-3:]).mean() > 5


def test_train_and_eval_draw_different_scenes(distracted_env):
    model = distracted_env.unwrapped.sim.model._model
    randomizer = SceneRandomizer(model, "agentview")
    draws = {}
    for split in ("train", "eval"):
        randomizer.randomize(distraction_rng(0, split))
        draws[split] = randomizer.state()
    assert all(not np.array_equal(draws["train"][k], draws["eval"][k]) for k in ("mat_rgba", "cam_pos"))
    distracted_env.reset(seed=0)  # leave the shared env in a drawn state


def test_plain_env_keeps_the_default_look():
    env = gym.make("Robosuite-Door-v0", image_size=SIZE)
    model = env.unwrapped.sim.model._model
    colours = model.mat_rgba.copy()
    first, _ = env.reset(seed=0)
    second, _ = env.reset(seed=0)
    np.testing.assert_array_equal(model.mat_rgba, colours)
    np.testing.assert_array_equal(first, second)
    env.close()
