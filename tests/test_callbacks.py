"""Callbacks: evaluation on the eval split in env frames, metric diagnostics, atomic resumable checkpoints."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor

from conftest import TinyImageEnv
from peers_helpers import tiny_kwargs
from sb3_rap import DBCSAC, RAPSAC, DrQSAC, MICoSAC, PixelSAC
from sb3_rap.callbacks import (
    DistractionEvalCallback,
    MetricDiagnosticsCallback,
    ResumableCheckpointCallback,
    diagnose,
    latest_checkpoint,
    load_checkpoint,
)
from sb3_rap.callbacks.checkpoint import save_checkpoint
from sb3_rap.files import read_jsonl, write_json
from sb3_rap.nn.distances import mico_distance, rap_distance_parts
from sb3_rap.objectives.base import bound_violation_rate

HORIZON = 10


class SplitEnv(TinyImageEnv):
    """The tiny image env with the attributes of the package's envs: a split and an action repeat."""

    def __init__(self, split: str = "train", action_repeat: int = 4):
        super().__init__(size=16, channels=9, horizon=HORIZON)
        self.split, self.action_repeat = split, action_repeat


def make_model(algo=PixelSAC, **overrides):
    kwargs = tiny_kwargs(algo, learning_starts=20, batch_size=8, buffer_size=500)
    kwargs.update(overrides)
    model = algo("CnnPolicy", Monitor(SplitEnv()), **kwargs)
    model.set_logger(configure(None, []))
    return model


def test_eval_callback_counts_env_frames_writes_results_and_keeps_best(tmp_path):
    model = make_model()
    results, best = tmp_path / "eval.jsonl", tmp_path / "best.zip"
    callback = DistractionEvalCallback(
        Monitor(SplitEnv("eval")), eval_freq=20, n_eval_episodes=2, results_path=results, best_model_path=best
    )
    model.learn(60, callback=callback)
    rows = read_jsonl(results)
    assert [r["agent_steps"] for r in rows] == [20, 40, 60]  # no second evaluation at the end
    assert [r["env_frames"] for r in rows] == [80, 160, 240]  # agent steps x action repeat 4
    for row in rows:
        assert row["lengths"] == [HORIZON, HORIZON]
        assert row["mean"] == pytest.approx(np.mean(row["returns"]))
        assert row["std"] == pytest.approx(np.std(row["returns"]))
    assert callback.best_mean == max(r["mean"] for r in rows)
    assert PixelSAC.load(best).num_timesteps in [
        r["agent_steps"] for r in rows if r["mean"] == callback.best_mean
    ]

    # continuing with the step counter keeps the schedule and the rows (and the best) already written
    again = DistractionEvalCallback(
        Monitor(SplitEnv("eval")), eval_freq=20, n_eval_episodes=1, results_path=results
    )
    model.learn(30, callback=again, reset_num_timesteps=False)
    assert [r["agent_steps"] for r in read_jsonl(results)] == [
        20,
        40,
        60,
        80,
        90,
    ]  # 90: at the end of training
    assert again.best_mean >= callback.best_mean


def test_eval_callback_logs_eval_keys(tmp_path):
    model = make_model()
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(
        20, callback=DistractionEvalCallback(Monitor(SplitEnv("eval")), eval_freq=20, n_eval_episodes=1)
    )
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    assert {"eval/mean_reward", "eval/std_reward", "eval/env_frames", "eval/mean_ep_length"} <= set(header)


def test_eval_callback_refuses_the_training_split():
    with pytest.raises(ValueError, match="split='eval'"):
        DistractionEvalCallback(Monitor(SplitEnv("train")), eval_freq=10)
    with pytest.raises(ValueError, match="eval_freq must be >= 1"):
        DistractionEvalCallback(Monitor(SplitEnv("eval")), eval_freq=0)


def test_bound_violation_rate_by_hand():
    gaps, distances = torch.tensor([0.5, 2.0, 1.0, 3.0]), torch.tensor([1.0, 1.0, 1.0, 4.0])
    assert bound_violation_rate(gaps, distances) == 0.25  # only 2.0 > 1.0; 1.0 > 1.0 is not a violation


@pytest.mark.parametrize("algo", [RAPSAC, MICoSAC, DBCSAC])
def test_diagnostics_callback_logs_each_metric_method(algo):
    model = make_model(algo)
    callback = MetricDiagnosticsCallback(log_freq=15)
    model.learn(40, callback=callback)
    logs = callback.last
    assert {
        "distance_mean",
        "distance_std",
        "distance_min",
        "distance_max",
        "value_gap_mean",
        "bound_violation_rate",
    } <= set(logs)
    assert 0.0 <= logs["bound_violation_rate"] <= 1.0
    assert logs["distance_min"] <= logs["distance_mean"] <= logs["distance_max"]
    assert {"effective_rank", "mean_cosine", "dimension_std"} <= set(logs)
    assert ("reward_sigma_mean" in logs) == (algo is RAPSAC)  # RAP's Gaussian reward head
    assert ("dynamics_mse" in logs) == (algo in (RAPSAC, DBCSAC))
    assert all(np.isfinite(v) for v in logs.values())


@pytest.mark.parametrize("algo", [RAPSAC, MICoSAC])
def test_diagnose_uses_the_distance_each_method_learns(algo):
    model = make_model(algo)
    model.learn(30)
    data = model.replay_buffer.sample(8)
    torch.manual_seed(3)
    logs = diagnose(model, data.observations, data.actions, data.next_observations)
    torch.manual_seed(3)
    j = torch.randperm(8)  # the pairs diagnose draws first
    policy = model.policy
    with torch.no_grad():
        z = policy.extract_features(data.observations, policy.encoder)
        if algo is RAPSAC:
            # Def. 5.4 in the units RAPSAC's default fits (docs/learning.md 1l)
            c, k = model.objective.units.units().tolist()
            norm_part, theta = rap_distance_parts(z, z[j])
            d = c * norm_part + k * theta
            sigma = model.objective.reward_head(z)[1].mean()
            assert logs["reward_sigma_mean"] == pytest.approx(float(sigma), rel=1e-5)
        else:  # MICo's online distance to the target encoder's embedding
            d = mico_distance(
                z, policy.extract_features(data.observations, policy.encoder_target)[j], model.objective.beta
            )
    assert logs["distance_mean"] == pytest.approx(float(d.mean()), rel=1e-5)
    assert logs["distance_max"] == pytest.approx(float(d.max()), rel=1e-5)


@pytest.mark.parametrize("algo", [PixelSAC, DrQSAC])
def test_diagnostics_of_a_method_without_learned_metric_are_the_collapse_measures(algo):
    model = make_model(algo)
    callback = MetricDiagnosticsCallback(log_freq=15)
    model.learn(40, callback=callback)
    assert set(callback.last) == {"effective_rank", "mean_cosine", "dimension_std", "squared_norm"}
    assert 0.0 <= callback.last["effective_rank"] <= model.features_dim
    assert -1.0 <= callback.last["mean_cosine"] <= 1.0


def test_diagnostics_refuse_a_model_that_is_not_a_metric_sac():
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", "Pendulum-v1", learning_starts=5, buffer_size=100, device="cpu")
    with pytest.raises(ValueError, match="need a MetricSAC"):
        model.learn(10, callback=MetricDiagnosticsCallback(log_freq=5))


def test_checkpoint_callback_keeps_one_complete_checkpoint_and_resumes(tmp_path):
    model = make_model()
    model.learn(50, callback=ResumableCheckpointCallback(save_freq=20, folder=tmp_path))
    checkpoint = latest_checkpoint(tmp_path)
    assert checkpoint.agent_steps == 40
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "latest.json",
        "step_000000040",
    ]  # no temporary files
    resumed = load_checkpoint(PixelSAC, checkpoint, Monitor(SplitEnv()), device="cpu")
    assert resumed.num_timesteps == 40 and resumed._n_updates == checkpoint.n_updates > 0
    assert resumed.replay_buffer.size() == 40
    resumed.set_logger(configure(None, []))
    resumed.learn(60 - resumed.num_timesteps, reset_num_timesteps=False)
    assert resumed.num_timesteps == 60
    assert resumed._n_updates == 60 - 20  # as uninterrupted: one per step after learning_starts


def test_a_checkpoint_that_fails_midway_leaves_the_last_one_intact(tmp_path, monkeypatch):
    model = make_model()
    model.learn(20)
    first = save_checkpoint(model, tmp_path)
    model.learn(10, reset_num_timesteps=False)

    def killed(path):
        path.write(b"half a buffer")
        raise KeyboardInterrupt("killed while writing")

    monkeypatch.setattr(model, "save_replay_buffer", killed)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, tmp_path)
    assert latest_checkpoint(tmp_path) == first
    assert not list(tmp_path.rglob("*.tmp"))  # the half-written file was removed
    assert load_checkpoint(PixelSAC, first, Monitor(SplitEnv()), device="cpu").num_timesteps == 20


def test_json_lines_drop_a_last_line_cut_by_a_kill(tmp_path):
    path = tmp_path / "rows.jsonl"
    path.write_text(json.dumps({"a": 1}) + "\n" + '{"a": ')
    assert read_jsonl(path) == [{"a": 1}]
    path.write_text('{"a": \n' + json.dumps({"a": 1}) + "\n")
    with pytest.raises(ValueError, match="line 1 is not JSON"):
        read_jsonl(path)
    write_json(tmp_path / "x.json", {"b": [1, 2]})
    assert json.loads((tmp_path / "x.json").read_text()) == {"b": [1, 2]}
