"""The update-by-update recorder of the learning benchmark (`bench_learning.py --record-updates`,
`benchmarks/probe_updates.py`): what it writes, that it leaves the run's numerics alone, and its blow-up rule."""

import importlib.util
import json
from pathlib import Path

import numpy as np

_BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, _BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


bench_learning = _load("bench_learning")
probe_updates = _load("probe_updates")


def test_a_blow_up_is_a_critic_loss_over_ten_times_the_median_of_the_200_updates_before():
    """By hand: 200 updates at 1, then 5 (not over 10x), 11 (over), 1 (not)."""
    loss = np.array([1.0] * 200 + [5.0, 11.0, 1.0])
    assert probe_updates.blow_ups(loss).tolist() == [201]
    assert probe_updates.blow_ups(np.ones(150)).tolist() == []  # under one window: none


def _pixel_job(path: Path, record_from: int | None) -> dict:
    kwargs = {
        **bench_learning.PIXEL_KWARGS,
        "learning_starts": 60,
        "batch_size": 16,
        "policy_kwargs": dict(net_arch=[32, 32], features_extractor_kwargs=dict(features_dim=16, channels=8)),
    }
    return dict(
        task="PixelPendulum-natural-v0",
        method="rapsac",
        seed=0,
        steps=120,
        eval_freq=120,
        episodes=1,
        kwargs=kwargs,
        env_kwargs=bench_learning.PIXEL_ENV["PixelPendulum-natural-v0"],
        eval_env_kwargs=dict(split="eval"),
        path=str(path),
        record_from=record_from,
    )


def test_recording_every_update_writes_each_one_and_leaves_the_run_as_it_was(tmp_path, monkeypatch):
    """A short real RAPSAC run on the pixel Pendulum, recorded from step 80: one row per step 80-120, each
    after the first with the probe's moves and SB3's training log; the final return equals the same run's
    without the recorder, which draws nothing."""
    monkeypatch.syspath_prepend(str(_BENCHMARKS))
    run = tmp_path / "a" / "runs" / "PixelPendulum-natural-v0" / "rapsac"
    recorded = bench_learning.run_one(_pixel_job(run / "seed0.json", record_from=80))
    plain = bench_learning.run_one(_pixel_job(tmp_path / "b" / "seed0.json", record_from=None))
    assert recorded["final"] == plain["final"]
    rows = json.loads((run / "seed0_updates.json").read_text())
    assert [row["step"] for row in rows] == list(range(80, 121))
    assert "z_move" not in rows[0] and all(row["z_move"] >= 0 for row in rows[1:])
    assert all(np.isfinite(row["critic_loss"]) and np.isfinite(row["rap_loss"]) for row in rows)
    assert all(row["encoder_step"] > 0 for row in rows[1:])  # every step after learning_starts updates
    assert not (tmp_path / "b" / "seed0_updates.json").exists()
    assert bench_learning.load_runs(tmp_path / "a") == [recorded]  # the report reads runs, not records
