"""The learning benchmark's statistics for finals given by hand (`bench_learning.py scores`)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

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
