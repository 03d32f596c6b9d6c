"""Experiment tooling: config checks, the runner (one process, a process pool, a local Ray cluster), failed
runs, resume after a kill, reports, plots and t-SNE on real pixel DMC runs."""

from __future__ import annotations

import functools
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from sb3_rap import PixelSAC
from sb3_rap.cli import main
from sb3_rap.experiments import runner
from sb3_rap.experiments.config import ConfigError, parse_assignments, resolve_hyperparams
from sb3_rap.experiments.layout import run_folder
from sb3_rap.experiments.report import bootstrap_intervals
from sb3_rap.experiments.results import load_evaluations
from sb3_rap.experiments.runner import run_grid
from sb3_rap.experiments.spec import RunOptions, expand_grid, parse_sweep
from sb3_rap.experiments.tsne import Latents, plot_tsne, tsne
from sb3_rap.files import read_json, read_jsonl

TASK = "DMC-cartpole-swingup-natural-v0"  # action repeat 8: one episode is 125 agent steps
TINY = {
    "buffer_size": 1000,
    "batch_size": 16,
    "learning_starts": 50,
    "policy_kwargs": {"net_arch": [32, 32], "features_extractor_kwargs": {"features_dim": 16, "channels": 8}},
    "env_kwargs": {"image_size": 32, "fast_render": True},
}
OPTIONS = RunOptions(eval_freq=100, eval_episodes=1, threads=1)


def write_config(folder, text: str) -> None:
    folder.mkdir(exist_ok=True)
    (folder / "rapsac.yml").write_text(text)


@pytest.mark.parametrize(
    "section, match",
    [
        (
            "  learning_rat: 0.1",
            (
                r"rapsac.yml: DMC-cartpole-swingup-natural-v0: unknown key 'learning_rat' for RAPSAC\. "
                r"Did you mean 'learning_rate'\?"
            ),
        ),
        (
            "  learning_rate: 5e-4",
            (
                r"rapsac.yml: DMC-cartpole-swingup-natural-v0: 'learning_rate' must be float .*"
                r"YAML reads 5e-4 as a string"
            ),
        ),
        (
            "  batch_size: [128]",
            r"rapsac.yml: DMC-cartpole-swingup-natural-v0: 'batch_size' must be int, got list",
        ),
        ("  policy_kwargs: {net_arch: [32, x]}", r"rapsac.yml: .*\.policy_kwargs: 'net_arch' must be"),
        (
            "  policy_kwargs: {features_extractor_kwargs: {kernel: [3]}}",
            r"\.policy_kwargs\.features_extractor_kwargs: unknown key 'kernel' for PixelEncoder",
        ),
        ("  env_kwargs: {image_size: 32.5}", r"\.env_kwargs: 'image_size' must be int, got float"),
        (
            "  env_kwargs: {background: none}",
            r"\.env_kwargs: 'background' cannot be set here: fixed by the env id",
        ),
        ("  env_kwargs: {split: eval}", r"\.env_kwargs: 'split' cannot be set here"),
        ("  frame_stack: 3", r"'frame_stack' cannot be set here: the envs stack frames themselves"),
        ("  seed: 3", r"'seed' cannot be set here: set per run"),
        ("  mico_weight: 0.5", r"unknown key 'mico_weight' for RAPSAC"),
    ],
)
def test_config_errors_name_the_key_and_the_file(tmp_path, section, match):
    write_config(tmp_path, f"{TASK}:\n{section}\n")
    with pytest.raises(ConfigError, match=match):
        resolve_hyperparams("rapsac", TASK, tmp_path / "rapsac.yml")


def test_config_files_are_data_and_their_layout_is_checked(tmp_path):
    write_config(tmp_path, "DMC-cartpole-swingup-nature-v0:\n  batch_size: 8\n")
    with pytest.raises(
        ConfigError, match=r"rapsac.yml: 'DMC-cartpole-swingup-nature-v0' is not a registered env id"
    ):
        resolve_hyperparams("rapsac", TASK, tmp_path / "rapsac.yml")
    write_config(tmp_path, f"{TASK}:\n  batch_size: !!python/object/apply:os.getcwd []\n")
    with pytest.raises(ConfigError, match="not valid YAML"):  # safe_load: no Python objects
        resolve_hyperparams("rapsac", TASK, tmp_path / "rapsac.yml")
    write_config(tmp_path, f"_base: &base\n  batch_size: 8\n{TASK}:\n  <<: *base\n  n_timesteps: 10\n")
    assert resolve_hyperparams("rapsac", TASK, tmp_path / "rapsac.yml") == {
        "batch_size": 8,
        "n_timesteps": 10,
    }
    with pytest.raises(ConfigError, match="no such config file"):
        resolve_hyperparams("rapsac", TASK, tmp_path / "missing.yml")


def test_overrides_and_sweeps_are_checked_and_labelled(tmp_path):
    assert parse_assignments(["policy_kwargs.net_arch=[8, 8]", "train_freq=[1, episode]"]) == {
        "policy_kwargs": {"net_arch": [8, 8]},
        "train_freq": [1, "episode"],
    }
    # YAML 1.1 reads 1e-5 as a string; as an option value it is the number
    assert parse_assignments(["angle_weight=1e-5", "preset=paper"]) == {
        "angle_weight": 1e-5,
        "preset": "paper",
    }
    with pytest.raises(
        ConfigError, match=r"--set/--sweep/--timesteps \(pixelsac, .*\): unknown key 'rap_coef' for PixelSAC"
    ):
        expand_grid(["pixelsac"], [TASK], [0], overrides={"rap_coef": 0.1})
    with pytest.raises(ConfigError, match=r"--sweep 'rap_coef=0.1': give the values as a YAML list"):
        parse_sweep(["rap_coef=0.1"])
    with pytest.raises(ConfigError, match="runs named twice"):
        expand_grid(["pixelsac"], [TASK], [0, 0])
    assert parse_sweep(["a=[1, 2]", "b.c=[x]"]) == [{"a": 1, "b.c": "x"}, {"a": 2, "b.c": "x"}]
    specs = expand_grid(
        ["rapsac"],
        [TASK],
        [0, 1],
        overrides={"train_freq": [1, "episode"]},
        sweep=["rap_coef=[0.1, 0.5]"],
        timesteps=300,
    )
    assert [s.run_id for s in specs] == [
        f"rapsac+rap_coef={v}/{TASK}/seed_{seed}" for v in (0.1, 0.5) for seed in (0, 1)
    ]
    assert specs[0].hyperparams["train_freq"] == (1, "episode")  # a tuple, as SB3 wants it
    assert specs[0].hyperparams["n_timesteps"] == 300 and specs[0].hyperparams["env_kwargs"] == {
        "action_repeat": 8
    }


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    """Two seeds of RAP and pixel SAC on distracted cartpole, run one after another, after a failing run."""
    out = tmp_path_factory.mktemp("results")
    failing = expand_grid(
        ["pixelsac"], [TASK], [0], overrides=TINY, sweep=["env_kwargs.image_size=[8]"], timesteps=200
    )
    specs = failing + expand_grid(["rapsac", "pixelsac"], [TASK], [0, 1], overrides=TINY, timesteps=200)
    return out, run_grid(specs, OPTIONS, out)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:Treating image space as channels-last")  # the failing run's 8x8 images
def test_local_runner_records_every_run_and_a_failure_does_not_stop_the_others(local_results):
    out, statuses = local_results
    assert [s["status"] for s in statuses] == ["failed", "done", "done", "done", "done"]
    failed = run_folder(out, "pixelsac+env_kwargs.image_size=8", TASK, 0)
    assert "too small for the encoder" in statuses[0]["error"] and "Traceback" in failed.error.read_text()
    index = pd.read_csv(out / "index.csv")
    assert len(index) == 5 and sorted(index["status"]) == ["done"] * 4 + ["failed"]
    for status in statuses[1:]:
        folder = run_folder(out, status["method"], TASK, status["seed"])
        rows = read_jsonl(folder.evaluations)
        assert [(r["agent_steps"], r["env_frames"]) for r in rows] == [
            (100, 800),
            (200, 1600),
        ]  # x action repeat 8
        assert status["final_mean"] == rows[-1]["mean"] and folder.final_model.is_file()
        assert yaml.safe_load(folder.config.read_text())["hyperparams"]["env_kwargs"]["image_size"] == 32
    progress = pd.read_csv(run_folder(out, "rapsac", TASK, 0).logs(0) / "progress.csv")
    assert progress["diagnostics/bound_violation_rate"].dropna().between(0, 1).all()


@pytest.mark.slow
def test_report_tables_and_figures_match_the_runs(local_results, capsys):
    out, _ = local_results
    main(["report", str(out), "--reps", "300"])
    report = out / "report"
    table = pd.read_csv(report / "table.csv", index_col="Task")
    assert list(table.index) == [TASK] and list(table.columns) == ["RAP", "SAC"]  # Table 1 layout and order
    for method, column in (("rapsac", "RAP"), ("pixelsac", "SAC")):
        finals = [read_jsonl(run_folder(out, method, TASK, seed).evaluations)[-1]["mean"] for seed in (0, 1)]
        assert table.loc[TASK, column] == f"{np.mean(finals):.2f} ± {np.std(finals):.2f}"
        iqm = pd.read_csv(report / "iqm.csv").set_index("method").loc[method]
        assert iqm["runs"] == 2 and iqm["ci_low"] <= iqm["iqm"] <= iqm["ci_high"]
        assert iqm["iqm"] == pytest.approx(np.mean(finals))  # the IQM of two values is their mean
    assert "| Task | RAP | SAC |" in (report / "table.md").read_text()
    assert (
        "pixelsac+env_kwargs.image_size=8" in (report / "report.md").read_text()
    )  # the failed run is listed
    assert (report / "curves.png").stat().st_size > 10_000 and (report / "iqm.png").stat().st_size > 5_000
    assert "RAP" in capsys.readouterr().out
    assert set(load_evaluations(out)["method"]) == {
        "rapsac",
        "pixelsac",
    }  # failed runs stay out of the results


def test_bootstrap_intervals_are_reproducible_and_leave_numpy_global_generator_alone():
    """rliable resamples from numpy's global generator whatever random_state says; the helper seeds it."""
    iqm = lambda x: np.array([np.mean(np.sort(x[:, 0])[3:9])])
    scores = {"a": np.random.default_rng(0).normal(size=(12, 1))}
    np.random.seed(123)
    expected_next = np.random.random()
    np.random.seed(123)
    first = bootstrap_intervals(scores, iqm, reps=200, seed=0)[1]["a"]
    assert np.random.random() == expected_next  # the caller's stream goes on as if nothing ran
    assert np.array_equal(bootstrap_intervals(scores, iqm, reps=200, seed=0)[1]["a"], first)
    assert not np.array_equal(bootstrap_intervals(scores, iqm, reps=200, seed=1)[1]["a"], first)


@pytest.mark.slow
def test_tsne_of_the_runs(local_results, capsys):
    out, _ = local_results
    png = out / "tsne.png"
    main(
        [
            "tsne",
            str(out),
            "--task",
            TASK,
            "--methods",
            "rapsac,pixelsac",
            "--episodes",
            "1",
            "--png",
            str(png),
        ]
    )
    assert png.stat().st_size > 20_000
    with pytest.raises(SystemExit, match="no final model for micosac"):
        main(["tsne", str(out), "--task", TASK, "--methods", "micosac"])


def test_tsne_draws_a_collapsed_encoder_as_a_message(tmp_path):
    rng = np.random.default_rng(0)
    spread = Latents(rng.normal(size=(12, 4)), rng.normal(size=12), ["a"] * 6 + ["b"] * 6)
    collapsed = Latents(np.ones((12, 4)), np.zeros(12), ["a"] * 12)
    assert tsne(collapsed.embeddings) is None and tsne(spread.embeddings).shape == (12, 2)
    plot_tsne({"RAP": (None, collapsed), "MICo": (tsne(spread.embeddings), spread)}, tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 10_000


class KillAt(BaseCallback):
    """Stands in for a kill: the run stops with an error at ``step``."""

    def __init__(self, step: int) -> None:
        super().__init__()
        self.step = step

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.step:
            raise RuntimeError(f"simulated kill at step {self.num_timesteps}")
        return True


def kill_at_350(spec):
    return [KillAt(350)]


@pytest.mark.slow
def test_a_killed_run_resumes_from_its_checkpoint_with_its_options_to_the_same_total(
    tmp_path, capsys, monkeypatch
):
    overrides = tmp_path / "tiny.yml"
    overrides.write_text(yaml.safe_dump(TINY))
    out = str(tmp_path / "out")
    args = ["run", "--out", out, "--threads", "1", "--no-progress-bar"]
    grid = ["--methods", "pixelsac", "--tasks", TASK, "--timesteps", "400", "--overrides", str(overrides)]
    grid += ["--eval-freq", "100", "--eval-episodes", "1", "--checkpoint-freq", "200"]
    monkeypatch.setattr(runner, "run_grid", functools.partial(run_grid, extra_callbacks=kill_at_350))
    with pytest.raises(SystemExit, match="1 run"):
        main([*args, *grid])
    monkeypatch.undo()
    folder = run_folder(out, "pixelsac", TASK, 0)
    killed = folder.read_status()
    assert killed["status"] == "failed" and "simulated kill at step 350" in killed["error"]
    assert [r["agent_steps"] for r in read_jsonl(folder.evaluations)] == [100, 200, 300]
    assert read_json(folder.checkpoints / "latest.json")["agent_steps"] == 200

    with pytest.raises(SystemExit, match=r"--eval-episodes 10 differs from the saved 1"):
        main([*args, "--resume", "--eval-episodes", "10"])
    specs = expand_grid(["pixelsac"], [TASK], [0], overrides={**TINY, "batch_size": 8}, timesteps=400)
    options = RunOptions(eval_freq=100, eval_episodes=2, checkpoint_freq=200)
    with pytest.raises(ValueError, match=r"seed_0: hyperparams .*, eval_episodes 2 \(was 1\)"):
        run_grid(specs, options, out, resume=True)  # the same check from Python
    main([*args, "--resume"])  # the grid and options saved in grid.yaml
    status = folder.read_status()
    assert status["status"] == "done" and status["resumed_from"] == 200 and status["agent_steps"] == 400
    # the evaluation at 300 came after the checkpoint: it is dropped and done again, not duplicated
    rows = read_jsonl(folder.evaluations)
    assert [(r["agent_steps"], len(r["returns"])) for r in rows] == [(100, 1), (200, 1), (300, 1), (400, 1)]
    assert (folder.logs(200) / "progress.csv").is_file()
    final = PixelSAC.load(folder.final_model, custom_objects={"buffer_size": 1})
    # as many gradient steps as uninterrupted: one per agent step after learning_starts
    assert final.num_timesteps == 400 and final._n_updates == 400 - TINY["learning_starts"]
    assert "1 of 1 runs done" in capsys.readouterr().out

    main([*args, "--resume", *grid])  # the same values given again; a done run is left alone
    assert folder.read_status()["seconds"] == status["seconds"]
    with pytest.raises(SystemExit, match="nothing to resume"):
        main(["run", "--out", str(tmp_path / "elsewhere"), "--resume"])


class Probe(BaseCallback):
    """At ``step`` of seed 1: what status.json, index.csv and a report of the grid say while it runs."""

    seen: ClassVar[dict] = {}

    def __init__(self, out, step: int) -> None:
        super().__init__()
        self.out, self.step = out, step

    def _on_step(self) -> bool:
        if self.num_timesteps == self.step:
            index = pd.read_csv(self.out / "index.csv").set_index("seed")
            Probe.seen.update(
                status=run_folder(self.out, "pixelsac", TASK, 1).read_status(),
                index=index[["status", "agent_steps"]].to_dict("index"),
            )
            main(["report", str(self.out), "--reps", "50"])
            Probe.seen["report"] = (self.out / "report" / "report.md").read_text()
        return True


@pytest.mark.slow
def test_status_and_index_follow_a_running_grid_and_report_on_what_is_done(tmp_path):
    specs = expand_grid(["pixelsac"], [TASK], [0, 1], overrides=TINY, timesteps=100)
    options = RunOptions(eval_freq=100, eval_episodes=1, threads=1, status_interval=0)
    Probe.seen.clear()
    probe_seed_1 = lambda spec: [Probe(tmp_path, 80)] if spec.seed == 1 else []
    run_grid(specs, options, tmp_path, extra_callbacks=probe_seed_1)
    status, index, report = Probe.seen["status"], Probe.seen["index"], Probe.seen["report"]
    assert status["status"] == "running" and status["agent_steps"] == 79  # at the end of the last rollout
    assert index == {0: {"status": "done", "agent_steps": 100}, 1: {"status": "running", "agent_steps": 79}}
    assert "Runs not done" in report and f"pixelsac/{TASK}/seed_1" in report
    assert pd.read_csv(tmp_path / "index.csv")["agent_steps"].tolist() == [100, 100]


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["pool", "ray"])
def test_parallel_backends_run_two_seeds_of_two_methods(tmp_path, backend):
    overrides = {**TINY, "learning_starts": 40}
    specs = expand_grid(
        ["rapsac", "pixelsac"], ["DMC-cartpole-swingup-none-v0"], [0, 1], overrides=overrides, timesteps=60
    )
    options = RunOptions(eval_freq=60, eval_episodes=1, threads=1, progress_bar=True)
    if backend == "ray":
        ray = pytest.importorskip("ray")
        ray.init(num_cpus=2, include_dashboard=False, object_store_memory=100 * 1024**2, log_to_driver=False)
        try:
            statuses = run_grid(specs, options, tmp_path, backend="ray")
        finally:
            ray.shutdown()
    else:
        statuses = run_grid(specs, options, tmp_path, workers=2)
    assert [s["run_id"] for s in statuses] == [s.run_id for s in specs]
    assert all(s["status"] == "done" and s["agent_steps"] == 60 for s in statuses), statuses
    assert len(load_evaluations(tmp_path)) == 4
