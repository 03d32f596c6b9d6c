"""The invariance probe of the learning benchmark (`benchmarks/probe_distractor_invariance.py`): each kind of
pair changes only what it names, on the real pixel Pendulum over its held-out footage."""

import numpy as np
import pytest

from sb3_rap.envs.pendulum import ROD


@pytest.fixture
def probe(benchmark_module):
    return benchmark_module("probe_distractor_invariance")


def frames(observations: np.ndarray) -> np.ndarray:
    """(N, k * 3, H, W) stacks -> (N, k, 3, H, W) RGB frames."""
    return observations.reshape(len(observations), -1, 3, *observations.shape[-2:])


def rods(observations: np.ndarray) -> np.ndarray:
    """(N, k * 3, H, W) stacks -> (N, k, H, W), True where a rod is drawn."""
    return (frames(observations) == np.array(ROD, np.uint8)[None, None, :, None, None]).all(axis=2)


def test_background_pairs_change_the_clip_and_nothing_the_agent_controls(probe):
    pairs = probe.paired_observations("PixelPendulum-natural-v0", episodes=2, steps=3)
    assert set(pairs) == {"base", "background", "agent", "actions"}  # no distractor on the plain task
    base, background, agent = pairs["base"], pairs["background"], pairs["agent"]
    assert base.shape == background.shape == agent.shape and len(base) == 2 * 3
    # the rod is drawn at the same pixels in both copies, and the clip differs around it
    np.testing.assert_array_equal(rods(base), rods(background))
    assert rods(base).any()
    sky = ~rods(base)
    differs = (frames(base) != frames(background)).any(axis=2)
    assert differs[sky].mean() > 0.5 and not differs[~sky].any()
    # the yardstick moves the rod itself
    assert (rods(base) != rods(agent)).any()


def test_distractor_pairs_exist_only_where_the_task_has_distractors(probe):
    pairs = probe.paired_observations("PixelPendulum-natural-distractor-v0", episodes=1, steps=2)
    assert set(pairs) == {"base", "background", "distractor", "agent", "actions"}
    # the distractors are rods too: another clip leaves every rod in place, other distractors move some
    np.testing.assert_array_equal(rods(pairs["base"]), rods(pairs["background"]))
    assert (rods(pairs["base"]) != rods(pairs["distractor"])).any()
