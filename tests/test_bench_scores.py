"""The learning benchmark: its statistics for finals given by hand (`bench_learning.py scores`) and the record one run writes."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import torch

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_learning.py"
_SPEC = importlib.util.spec_from_file_location("bench_learning", _PATH)
bench_learning = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench_learning)


def test_scores_by_hand_give_the_median_iqm_and_probability_of_improvement():
    """Finals 1..5 and 6..10, by hand: median 3 and 8; IQM (rliable: the mean of the middle 50%, one
    run trimmed at each end of five) 3 and 8; every run of the second above every run of the first, so
    P(second > first) = 1 in every bootstrap resample."""
    lines = bench_learning.compare_scores(bench_learning.parse_scores(["a: 1 2 3 4 5", "b: 10 9 8 7 6"]))
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]] for line in lines[2:]}
    assert rows["a"][0] == "1, 2, 3, 4, 5"
    assert rows["a"][1].startswith("3.0 [") and rows["a"][2].startswith("3.0 [")
    assert rows["b"][1].startswith("8.0 [") and rows["b"][2].startswith("8.0 [")
    assert rows["a"][3] == ""
    assert rows["b"][3] == "1.00 [1.00, 1.00]"


def test_scores_by_hand_refuse_an_item_without_values():
    with pytest.raises(SystemExit, match="name: v1 v2"):
        bench_learning.parse_scores(["a 1 2 3"])


def test_score_distribution_is_the_fraction_of_runs_above_each_tau(tmp_path):
    """Finals 1, 2, 3, 4 by hand: above tau = 0 all four runs, above 2.5 two of four, above 5 none; at
    0 and 5 every bootstrap resample agrees, so the interval is the point."""
    scores = {"a": np.array([[1.0], [2.0], [3.0], [4.0]])}
    profiles, intervals = bench_learning.score_distribution(scores, np.array([0.0, 2.5, 5.0]))
    np.testing.assert_allclose(profiles["a"], [1.0, 0.5, 0.0])
    low, high = intervals["a"]
    assert (low[0], high[0], low[2], high[2]) == (1.0, 1.0, 0.0, 0.0)
    assert low[1] < 0.5 < high[1]
    path = bench_learning.score_distribution_figure(scores, {"random": 0.0}, tmp_path / "s.png", "t")
    assert path.stat().st_size > 0


def test_a_run_records_its_final_and_the_numerics_that_drew_it(tmp_path):
    """A short real state run (SB3's SAC on Pendulum-v1): its JSON holds the curve, the final (the last
    evaluation's return), and the precision and CPU capability it ran with, since a seed's final depends on
    the numerics (docs/learning.md 1z)."""
    path = tmp_path / "runs" / "Pendulum-v1" / "sac" / "seed0.json"
    job = dict(
        task="Pendulum-v1",
        method="sac",
        seed=0,
        steps=200,
        eval_freq=100,
        episodes=1,
        kwargs={**bench_learning.STATE_KWARGS, "learning_starts": 100, "batch_size": 32},
        path=str(path),
    )
    result = bench_learning.run_one(job)
    assert json.loads(path.read_text()) == result
    assert [point["step"] for point in result["curve"]] == [100, 200]
    assert result["final"] == result["curve"][-1]["return"] < 0
    assert result["precision"] == "fp32"  # SB3's SAC has no autocast
    assert result["cpu_capability"] == torch.backends.cpu.get_cpu_capability()
