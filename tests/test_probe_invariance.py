"""The invariance probe of the learning benchmark (`benchmarks/probe_distractor_invariance.py`): each kind of
pair changes only what it names, on the real pixel Pendulum over its held-out footage."""

import json
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_rap import RAPSAC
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


def test_the_critics_actions_are_its_argmax_and_its_boltzmann_mean_over_the_grid(probe):
    # Q1 = -(a - z)^2 and Q2 = Q1 - 2a: the clipped double Q is Q1 for a <= 0 and falls for a > 0, so the greedy
    # action is z where z <= 0 (the grid's edge -1 below it) and 0 where z > 0 (Q1 alone would give z)
    def q_values(critic, z, a):
        q1 = -((a - z) ** 2)
        return q1, q1 - 2 * a

    policy = SimpleNamespace(min_q=lambda critic, z, a: th.min(*q_values(critic, z, a)))
    model = SimpleNamespace(policy=policy, critic=None, action_space=gym.spaces.Box(-1, 1, (1,)))
    # alpha = 1e-4: the grid's neighbours of each maximum weigh e^-1 at most and sit symmetrically around -0.3,
    # so the soft action is the greedy one
    model.entropy_coefficient = lambda: th.tensor(1e-4)
    greedy, soft = probe.critic_actions(model, th.tensor([[-0.3], [0.5], [-1.5]]))
    np.testing.assert_allclose(greedy.numpy(), [[-0.3], [0.0], [-1.0]], atol=1e-6)
    np.testing.assert_allclose(soft.numpy(), [[-0.3], [0.0], [-1.0]], atol=1e-5)
    # a Q flat in the action: the argmax is the grid's first point, the soft action the grid's mean, 0
    policy.min_q = lambda critic, z, a: th.zeros_like(a)
    greedy, soft = probe.critic_actions(model, th.zeros(2, 1))
    np.testing.assert_allclose(greedy.numpy(), [[-1.0], [-1.0]])
    np.testing.assert_allclose(soft.numpy(), [[0.0], [0.0]], atol=1e-6)
    model.action_space = gym.spaces.Box(-1, 1, (2,))
    with pytest.raises(SystemExit, match="1-D"):
        probe.critic_actions(model, th.zeros(1, 2))


def test_the_ratios_figure_has_a_panel_per_task_and_kind_of_pair(probe, tmp_path):
    ratios = {
        "distance": 0.3,
        "angle": 0.3,
        "actor": 0.4,
        "action": 0.5,
        "Q": 0.2,
        "greedy": 0.6,
        "soft": 0.5,
    }
    records = [
        {"task": task, "method": method, "pairs": kind, "ratios": ratios}
        for task, kinds in (
            ("PixelPendulum-natural-v0", ["background"]),
            ("X-distractor", ["background", "distractor"]),
        )
        for kind in kinds
        for method in ("pixelsac", "rapsac")
    ]
    path = probe.plot_ratios(records, tmp_path / "ratios.png")
    assert path.exists() and path.stat().st_size > 0


def test_the_probe_reads_a_saved_model_and_writes_its_ratios(probe, tmp_path, monkeypatch):
    task = "PixelPendulum-natural-v0"
    env = gym.make(task, split="train", image_size=48)
    folder = tmp_path / "runs" / task / "rapsac"
    folder.mkdir(parents=True)
    RAPSAC("CnnPolicy", env, buffer_size=10, learning_starts=0, seed=0).save(folder / "seed0.zip")
    out, figure = tmp_path / "ratios.json", tmp_path / "ratios.png"
    argv = [
        "probe",
        str(folder / "seed0.zip"),
        "--episodes",
        "1",
        "--steps",
        "3",
        "--out",
        str(out),
        "--figure",
        str(figure),
    ]
    monkeypatch.setattr("sys.argv", argv)
    probe.main()
    (record,) = json.loads(out.read_text())
    assert (record["task"], record["method"], record["pairs"]) == (task, "rapsac", "background")
    assert set(record["ratios"]) == {"distance", "angle", "actor", "action", "Q", "greedy", "soft"}
    for key, ratio in record["ratios"].items():  # each ratio is its two moves' quotient
        assert ratio == pytest.approx(record["moves"][key] / record["agent"][key])
    assert figure.exists()
