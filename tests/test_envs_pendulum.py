"""The pixel Pendulum: Gymnasium's physics and reward, drawn with numpy over the distracting backgrounds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.classic_control.pendulum import PendulumEnv

import sb3_rap.envs  # noqa: F401  (registers the ids)
from conftest import check_env_strictly
from sb3_rap.envs.backgrounds import background_mask
from sb3_rap.envs.pendulum import PIVOT, ROD, draw_pendulum


@pytest.mark.parametrize(
    "env_id",
    [
        "PixelPendulum-none-v0",
        "PixelPendulum-natural-v0",
        "PixelPendulum-noise-v0",
        "PixelPendulum-color-v0",
        "PixelPendulum-natural-distractor-v0",
    ],
)
def test_registered_pendulum_passes_both_checkers(env_id):
    env = gym.make(env_id, image_size=36)  # SB3's checker wants >= 36x36
    check_env_strictly(env)
    assert env.observation_space.shape == (9, 36, 36) and env.observation_space.dtype == np.uint8
    assert env.get_wrapper_attr("action_repeat") == 2


def test_drawing_puts_the_rod_where_the_angle_says():
    up, left = draw_pendulum(0.0, 21), draw_pendulum(np.pi / 2, 21)
    assert tuple(up[4, 10]) == ROD and tuple(up[16, 10]) != ROD  # above the pivot, not below
    assert tuple(left[10, 4]) == ROD and tuple(left[10, 16]) != ROD  # counter-clockwise: to the left
    assert tuple(up[10, 10]) == PIVOT
    # everything but rod and pivot is background by DBC's colour rule, the rod and pivot are not
    mask = background_mask(up)
    assert not mask[4, 10] and not mask[10, 10] and mask[0, 0]


def test_step_sums_gymnasiums_rewards_and_episodes_last_200_frames():
    env = gym.make("PixelPendulum-none-v0", image_size=16, action_repeat=4).unwrapped
    env.reset(seed=0)
    reference = PendulumEnv()
    reference.reset(seed=0)
    reference.state = env._pendulum.state.copy()
    _, reward, terminated, truncated, _ = env.step(np.array([0.5], np.float32))
    expected = sum(reference.step(np.array([1.0], np.float32))[1] for _ in range(4))  # 0.5 * max torque 2
    assert reward == pytest.approx(expected) and not terminated and not truncated
    steps = 1
    while not truncated:
        _, _, _, truncated, _ = env.step(env.action_space.sample())
        steps += 1
    assert steps == 50 == env.max_episode_steps


def test_train_and_eval_splits_show_different_footage_and_seeds_repeat():
    def frames(split, seed):
        env = gym.make("PixelPendulum-natural-v0", image_size=24, split=split)
        obs, _ = env.reset(seed=seed)
        return obs

    assert np.array_equal(frames("train", 3), frames("train", 3))
    assert not np.array_equal(frames("train", 3), frames("eval", 3))


def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="background must be one of"):
        gym.make("PixelPendulum-natural-v0", background="snow")
    with pytest.raises(ValueError, match="action_repeat must be an integer >= 1"):
        gym.make("PixelPendulum-natural-v0", action_repeat=0)
    with pytest.raises(ValueError, match="image_size must be an integer >= 8"):
        gym.make("PixelPendulum-natural-v0", image_size=4)


def test_a_distractor_is_drawn_at_its_pivot_under_the_agents_rod():
    # the distractor hangs down from (4, 4); the agent's rod points up from the centre
    frame = draw_pendulum(0.0, 21, distractors=((np.pi, 4.0, 4.0),))
    assert tuple(frame[4, 4]) == PIVOT and tuple(frame[10, 4]) == ROD  # its pivot, and its rod below it
    assert tuple(frame[10, 10]) == PIVOT and tuple(frame[4, 10]) == ROD  # the agent's, as without it
    crossing = draw_pendulum(0.0, 21, distractors=((np.pi, 10.0, 2.0),))  # hangs through the centre
    assert tuple(crossing[10, 10]) == PIVOT  # the agent's pivot is drawn over the distractor's rod


def test_distractors_swing_on_their_own_whatever_the_agent_does():
    def run(action, split="train"):
        env = gym.make("PixelPendulum-none-distractor-v0", image_size=16, split=split).unwrapped
        env.reset(seed=5)
        (distractor,) = env._distractors
        start, pivots = distractor.state.copy(), env._pivots.copy()
        for _ in range(10):
            env.step(np.array([action], np.float32))
        return start, pivots, distractor.state.copy(), env._pendulum.state.copy()

    start, pivots, after_push, agent_push = run(1.0)
    _, same_pivots, after_pull, agent_pull = run(-1.0)
    assert np.array_equal(pivots, same_pivots) and np.array_equal(after_push, after_pull)
    assert not np.allclose(agent_push, agent_pull)  # the agent's pendulum did follow its actions
    reference = PendulumEnv()  # Gymnasium's physics without torque, 2 physics steps per agent step
    reference.reset()
    reference.state = start.copy()
    for _ in range(20):
        reference.step(np.zeros(1, np.float32))
    np.testing.assert_allclose(after_push, reference.state)
    eval_pivots = run(1.0, split="eval")[1]
    assert not np.array_equal(pivots, eval_pivots)  # the split's own distraction stream


def test_distractors_default_to_none_and_a_negative_count_is_refused():
    assert gym.make("PixelPendulum-natural-v0", image_size=16).unwrapped._distractors == []
    with pytest.raises(ValueError, match="distractors must be an integer >= 0"):
        gym.make("PixelPendulum-natural-v0", distractors=-1)
    with pytest.raises(ValueError, match="contradicts the env id"):
        gym.make("PixelPendulum-natural-distractor-v0", distractors=2)
