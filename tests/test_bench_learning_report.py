"""The learning benchmark's report (`benchmarks/bench_learning.py report`) on runs gathered by hand from
several grids: a folder of run records, with no grid.json and no saved models."""

import json

import pytest


@pytest.fixture
def bench(benchmark_module):
    return benchmark_module("bench_learning")


def test_a_report_of_runs_gathered_from_several_grids(bench, tmp_path):
    for method, finals in {"pixelsac": [-130.0, -150.0, -140.0], "rapsac": [-120.0, -160.0, -125.0]}.items():
        folder = tmp_path / "runs" / "Pendulum-v1" / method
        folder.mkdir(parents=True)
        for seed, final in enumerate(finals):
            diagnostics = {
                "effective_rank": 8.0,
                "mean_cosine": 0.1,
                "dimension_std": 0.9,
                "squared_norm": 100.0,
            }
            curve = [
                {"step": 1000, "return": -1000.0} | diagnostics,
                {"step": 2000, "return": final} | diagnostics,
            ]
            record = {"task": "Pendulum-v1", "method": method, "seed": seed, "steps": 2000}
            (folder / f"seed{seed}.json").write_text(json.dumps(record | {"curve": curve, "final": final}))
    (tmp_path / "references.json").write_text(
        json.dumps({"Pendulum-v1": {"random": -1200.0, "best_constant": -1100.0}})
    )
    bench.report(tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "seeds 0-2; random policy -1200.0" in text
    assert "| pixelsac | -130, -150, -140 | -140.0 [" in text  # the median of the finals by hand
    assert "| rapsac | -120, -160, -125 | -125.0 [" in text
    assert (tmp_path / "curves_Pendulum-v1.png").exists() and (tmp_path / "scores_Pendulum-v1.png").exists()
