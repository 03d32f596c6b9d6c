"""Learning benchmark: does an objective help SAC learn? Seeds x tasks x methods, final returns with
median and IQM 95% intervals (rliable), learning curves and the collapse diagnostics over training.

    python benchmarks/bench_learning.py state --out results/bench_learning/state        # run (resumable)
    python benchmarks/bench_learning.py report --out results/bench_learning/state       # tables, figures
    python benchmarks/bench_learning.py scores --scores "pixelsac: -501 -349" "rapsac: -503 -342"  # by hand
        [--figure scores.png --references <out>/references.json --tasks <task>]  # their distributions

A method is a name of METHODS, optionally with overrides: ``rapsac+residual_dynamics=False``.
Each run writes ``<out>/runs/<task>/<method>/seed<k>.json`` when it ends (a pixel run also its model,
``seed<k>.zip``, for the t-SNE and the probes); a rerun skips finished runs.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

STATE_TASKS = ("Pendulum-v1", "InvertedPendulum-v5", "Reacher-v5")
STATE_METHODS = (
    "sac",
    "pixelsac",
    "rapsac",
    "rapsac+preset=paper",
    "rapsac+preset=official",
    "dbcsac+per_dimension=False",
    "rapsac+reward_correction=False",
    "rapsac+learned_dynamics=False",
    "micosac",
    "dbcsac",
    "rapsac+metric_units=fixed",  # the default's departures, undone one at a time
    "rapsac+absorbing_terminals=False",
)
# Shared by every method on the state tasks (the protocol for Pendulum).
STATE_KWARGS = dict(
    learning_rate=1e-3, learning_starts=500, batch_size=128, policy_kwargs=dict(net_arch=[256, 256])
)
# Distracted DMC (natural video, evaluated on the held-out footage), sized for a CPU.
# DMC cartpole-swingup is the longer run (--tasks DMC-cartpole-swingup-natural-v0 --steps 50000): on 2 CPU
# cores it needs hours per run before PixelSAC clears the constant action (docs/learning.md).
PIXEL_TASKS = ("PixelPendulum-natural-v0",)
PIXEL_METHODS = ("pixelsac", "rapsac", "micosac", "dbcsac", "drqsac", "rapsac+metric_units=fixed")
PIXEL_ENV = {
    "PixelPendulum-natural-v0": dict(image_size=48),
    "PixelPendulum-natural-distractor-v0": dict(image_size=48),
    "DMC-cartpole-swingup-natural-v0": dict(image_size=64, fast_render=True),
}
PIXEL_KWARGS = dict(
    learning_rate=1e-3,
    learning_starts=1000,
    batch_size=128,
    buffer_size=100_000,
    mixed_precision="auto",  # bf16 where the CPU has AMX or AVX512-BF16; fp32 where bf16 is emulated (slow)
    policy_kwargs=dict(net_arch=[256, 256], features_extractor_kwargs=dict(features_dim=50, channels=32)),
)


def saved_models_parser(description: str | None) -> argparse.ArgumentParser:
    """A probe's command line: the ``seed<k>.zip`` files of bench_learning pixel grids, as ``models``."""
    parser = argparse.ArgumentParser(
        description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "models", nargs="+", type=Path, help="seed<k>.zip files of bench_learning pixel grids"
    )
    return parser


def method_folder(path: Path | str) -> Path:
    """``runs/<task>/<label>/`` of a model a grid saved: ``seed<k>.zip`` there, or a ``--trace`` model in
    ``seed<k>_trace/``."""
    folder = Path(path).parent
    return folder.parent if folder.name.endswith("_trace") else folder


def saved_model_name(path: Path | str) -> str:
    """``"<label> seed<k>"``, or ``"<label> seed<k>_trace/step<n>"`` for a ``--trace`` model."""
    path = Path(path)
    folder = method_folder(path)
    return f"{folder.name} {path.relative_to(folder).with_suffix('')}"


def load_saved_model(path: Path | str, label: str | None = None):
    """A model a grid saved (see ``method_folder``), loaded on the CPU with its method's class; ``label``
    defaults to the method's folder, its label in the grid."""
    from sb3_rap.experiments.methods import method_class

    label = label or method_folder(path).name
    return method_class(method_spec(label)[0]).load(path, device="cpu")


def task_of(path: Path | str) -> str:
    """The env id of a model a grid saved: the folder above its method's (``runs/<task>/<label>/``)."""
    return method_folder(path).parent.name


def method_spec(label: str) -> tuple[str, dict]:
    """``"rapsac+preset=official+rap_coef=0.1"`` -> ``("rapsac", {"preset": "official", "rap_coef": 0.1})``;
    ``policy.<key>=<value>`` goes into ``policy_kwargs``: ``{"policy_kwargs": {"actor_encoder": "shared"}}``."""
    from sb3_rap.experiments.config import parse_assignment

    name, *overrides = label.split("+")
    kwargs, policy_kwargs = {}, {}
    for key, value in (parse_assignment(item, "method") for item in overrides):
        if key.startswith("policy."):
            policy_kwargs[key.removeprefix("policy.")] = value
        else:
            kwargs[key] = value
    if policy_kwargs:
        kwargs["policy_kwargs"] = policy_kwargs
    return name, kwargs


def with_overrides(base: dict, items: list[str]) -> dict:
    """``base`` with the ``--set key=value`` items applied (``policy.<key>`` merged into policy_kwargs)."""
    kwargs = dict(base)
    for key, value in (method_spec("x+" + "+".join(items))[1] if items else {}).items():
        kwargs[key] = {**kwargs.get(key, {}), **value} if key == "policy_kwargs" else value
    return kwargs


def make_model(label: str, env, seed: int, base_kwargs: dict):
    from stable_baselines3 import SAC

    from sb3_rap.experiments.methods import method_class

    name, overrides = method_spec(label)
    policy = "MlpPolicy" if len(env.observation_space.shape) == 1 else "CnnPolicy"
    policy_kwargs = {**base_kwargs.get("policy_kwargs", {}), **overrides.pop("policy_kwargs", {})}
    kwargs = {**base_kwargs, **overrides, "policy_kwargs": policy_kwargs}
    if name == "sac":
        return SAC(policy, env, seed=seed, device="cpu", **kwargs)
    return method_class(name)(policy, env, seed=seed, device="cpu", **kwargs)


def evaluate(model, env, episodes: int, seed: int) -> float:
    returns = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        done, total = False, 0.0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def embed(model, observations: np.ndarray):
    """phi(s) of observations as the env gives them (a batch), without gradient, as float32."""
    import torch as th

    with th.no_grad():
        return model.policy.embed(model.policy.obs_to_tensor(observations)[0]).float()


def embeddings(model, batch_size: int = 256):
    """phi(s) of a replay batch: the metric methods' encoder output, SB3 SAC's critic features."""
    import torch as th

    data = model.replay_buffer.sample(batch_size)
    with th.no_grad():
        if hasattr(model.policy, "embed"):
            return model.policy.embed(data.observations).float()
        return model.critic.extract_features(data.observations, model.critic.features_extractor).float()


def evaluation_point(model, eval_env, episodes: int) -> dict:
    """A point of a run's curve at the model's step: the held-out return, the collapse diagnostics of a
    replay batch, and RAP's units where the model has them."""
    from sb3_rap.nn.collapse import collapse_diagnostics

    point = {"step": model.num_timesteps, "return": evaluate(model, eval_env, episodes, 10_000)}
    if model.replay_buffer.size() >= 2:
        point.update(collapse_diagnostics(embeddings(model)))
    objective = getattr(model, "objective", None)
    if hasattr(objective, "current_angle_weight") and model._n_updates > 0:
        # RAP's k (a number, "auto" or the fitted angle unit)
        point["angle_weight"] = float(objective.current_angle_weight())
        if getattr(objective, "units", None) is not None:
            point["norm_unit"] = float(objective.units.units()[0])  # RAP's fitted c
    return point


def run_one(job: dict) -> dict:
    """Train one (task, method, seed), evaluating every ``eval_freq`` steps; write its JSON."""
    import gymnasium as gym
    import torch as th
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList

    import sb3_rap.envs  # noqa: F401  (registers the ids)

    th.set_num_threads(1)
    out = Path(job["path"])
    env = gym.make(job["task"], **job.get("env_kwargs", {}))
    eval_env = gym.make(job["task"], **{**job.get("env_kwargs", {}), **job.get("eval_env_kwargs", {})})
    model = make_model(job["method"], env, job["seed"], job["kwargs"])
    trace = Path(f"{out.with_suffix('')}_trace") if job.get("trace") else None
    if trace:  # SB3's training log beside the run, for probes over a run (numerics unchanged)
        from stable_baselines3.common.logger import configure

        model.set_logger(configure(str(trace), ["csv"]))
    curve: list[dict] = []

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % job["eval_freq"] == 0:
                curve.append(evaluation_point(model, eval_env, job["episodes"]))
                if trace:
                    model.save(trace / f"step{self.num_timesteps}.zip")
            return True

    callbacks = [Evaluate()]
    if job.get("record_from"):  # update by update from that step on (numerics unchanged)
        from probe_updates import UpdateRecorder

        out.parent.mkdir(parents=True, exist_ok=True)
        callbacks.append(UpdateRecorder(job["record_from"], out.with_name(f"{out.stem}_updates.json")))
    start = time.time()
    model.learn(job["steps"], callback=CallbackList(callbacks), log_interval=1 if trace else 4)
    result = {
        **{k: job[k] for k in ("task", "method", "seed", "steps")},
        "curve": curve,
        "final": curve[-1]["return"],
        "seconds": time.time() - start,
        # a seed's final depends on the numerics (docs/learning.md 1z): say which ran it
        "precision": "bf16" if getattr(model, "bf16_autocast", False) else "fp32",
        "cpu_capability": th.backends.cpu.get_cpu_capability(),
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    if job.get("save_model"):
        model.save(out.with_suffix(".zip"))  # for the report's t-SNE (first seed) and the probes
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(result))
    os.replace(tmp, out)
    return result


def reference_returns(task: str, episodes: int, env_kwargs: dict) -> dict:
    """A uniformly random policy's and the best constant action's (grid over [low, high]) mean return."""
    import gymnasium as gym

    import sb3_rap.envs  # noqa: F401

    env = gym.make(task, **env_kwargs)
    space = env.action_space

    class Policy:
        def __init__(self, action=None):
            self.action = action

        def predict(self, obs, deterministic=True):
            return (space.sample() if self.action is None else self.action), None

    space.seed(0)
    random_return = evaluate(Policy(), env, episodes, 10_000)
    grid = [np.full(space.shape, v, dtype=space.dtype) for v in np.linspace(-1, 1, 9)]
    grid = [
        np.clip(a * (space.high - space.low) / 2 + (space.high + space.low) / 2, space.low, space.high)
        for a in grid
    ]
    constant = max(evaluate(Policy(a), env, max(1, episodes // 2), 10_000) for a in grid)
    return {"random": random_return, "best_constant": constant}


def record_grid(path: Path, args: argparse.Namespace) -> dict:
    """Write the grid's arguments to ``path``; a grid resumed or extended in the same folder keeps
    the union of the seeds and methods run there, in their first order (the t-SNE reads the first seed)."""
    from sb3_rap.files import atomic_write

    grid = vars(args).copy()
    if path.exists():
        previous = json.loads(path.read_text())
        for key in ("seeds", "methods"):
            grid[key] = list(dict.fromkeys((previous.get(key) or []) + (grid[key] or [])))
    # atomically: a grid started beside this one in the same folder reads the file whole
    atomic_write(path, lambda f: f.write(json.dumps(grid, indent=1, default=str).encode()))
    return grid


def run_grid(
    args: argparse.Namespace,
    tasks,
    methods,
    base_kwargs: dict,
    env_kwargs: dict[str, dict],
    eval_env_kwargs: dict,
) -> None:
    """:param env_kwargs: keyword arguments of each task's env (by task id; none for a task not in it)"""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record_grid(out / "grid.json", args)
    jobs = []  # seed-major, so that a grid cut short holds whole seeds of every task and method
    for seed in args.seeds:
        for task in tasks:
            for method in methods:
                path = out / "runs" / task / method / f"seed{seed}.json"
                if not path.exists():
                    jobs.append(
                        dict(
                            task=task,
                            method=method,
                            seed=seed,
                            steps=args.steps,
                            eval_freq=args.eval_freq,
                            episodes=args.episodes,
                            kwargs=base_kwargs,
                            env_kwargs=env_kwargs.get(task, {}),
                            eval_env_kwargs=eval_env_kwargs,
                            path=str(path),
                            save_model=bool(eval_env_kwargs),  # pixels: the t-SNE and the probes
                            trace=args.trace,
                            record_from=args.record_updates,
                        )
                    )
    print(f"{len(jobs)} runs to do in {out} with {args.workers} workers")
    start = time.time()
    refs_path = out / "references.json"
    refs = json.loads(refs_path.read_text()) if refs_path.exists() else {}
    for task in tasks:
        if task not in refs:
            refs[task] = reference_returns(
                task, args.episodes, {**env_kwargs.get(task, {}), **eval_env_kwargs}
            )
    refs_path.write_text(json.dumps(refs, indent=1))
    with ProcessPoolExecutor(args.workers) as pool:
        for done, result in enumerate(pool.map(run_one, jobs), 1):
            print(
                f"[{done}/{len(jobs)} {time.time() - start:.0f}s] {result['task']} {result['method']} "
                f"seed {result['seed']}: final {result['final']:.1f} ({result['seconds']:.0f}s)",
                flush=True,
            )
    print(f"grid done in {time.time() - start:.0f}s")


def load_runs(out: Path) -> list[dict]:
    records = (out / "runs").glob("*/*/seed*.json")  # seed<k>.json, not a run's seed<k>_updates.json
    runs = [json.loads(p.read_text()) for p in records if p.stem.removeprefix("seed").isdigit()]
    return sorted(runs, key=lambda r: (r["task"], r["method"], r["seed"]))


def median_and_iqm(scores: dict[str, np.ndarray]) -> tuple[dict, dict]:
    """Median over runs (rliable's aggregate_median is the median over tasks of the run means) and IQM
    of (runs x 1) scores, with 95% stratified-bootstrap intervals (rliable, 2000 resamples, seed 0)."""
    from sb3_rap.experiments.report import bootstrap_intervals, rliable_modules

    metrics = rliable_modules()[1]
    agg = lambda x: np.array([np.median(x[:, 0]), metrics.aggregate_iqm(x)])
    return bootstrap_intervals(scores, agg)


def score_cells(m: str, scores: dict[str, np.ndarray], points: dict, intervals: dict) -> str:
    """``per seed | median [95% CI] | IQM [95% CI]`` of one method's (runs x 1) scores."""
    med, iqm = points[m]
    (ml, il), (mh, ih) = intervals[m]
    per_seed = ", ".join(f"{v:.0f}" for v in scores[m][:, 0])
    return f"{per_seed} | {med:.1f} [{ml:.1f}, {mh:.1f}] | {iqm:.1f} [{il:.1f}, {ih:.1f}]"


def improvement_cell(x: np.ndarray, y: np.ndarray) -> str:
    """``P [95% CI]``: rliable's probability of improvement P(X > Y) of (runs x 1) scores."""
    from sb3_rap.experiments.report import bootstrap_intervals, rliable_modules

    p, ci = bootstrap_intervals({"x": [x, y]}, rliable_modules()[1].probability_of_improvement)
    low, high = np.ravel(ci["x"])
    return f"{np.ravel(p['x'])[0]:.2f} [{low:.2f}, {high:.2f}]"


def parse_scores(items: list[str]) -> dict[str, np.ndarray]:
    """``["name: v1 v2 ...", ...]`` -> name -> (runs x 1) scores."""
    scores = {}
    for item in items:
        name, sep, values = item.partition(":")
        if not sep or not values.split():
            raise SystemExit(f"--scores wants 'name: v1 v2 ...', got {item!r}")
        scores[name.strip()] = np.array([float(v) for v in values.split()])[:, None]
    return scores


def compare_scores(scores: dict[str, np.ndarray]) -> list[str]:
    """The tables' statistics for finals given by hand (:func:`parse_scores`; for example the per-seed
    finals of docs/learning.md, from runs on other machines): per method median and IQM with 95%
    intervals, and P(final > the first method's)."""
    points, intervals = median_and_iqm(scores)
    names = list(scores)
    lines = ["| method | finals | median [95% CI] | IQM [95% CI] | P(final > " + names[0] + ") |"]
    lines.append("| --- | --- | --- | --- | --- |")
    for m in names:
        p = "" if m == names[0] else improvement_cell(scores[m], scores[names[0]])
        lines.append(f"| {m} | {score_cells(m, scores, points, intervals)} | {p} |")
    return lines


def score_distribution(scores: dict[str, np.ndarray], taus: np.ndarray) -> tuple[dict, dict]:
    """rliable's score distribution (its performance profile over runs): for each method the fraction of
    runs whose final return is above each tau, with 95% stratified-bootstrap intervals.

    A pixel seed's final is a draw from a wide distribution (docs/learning.md section 1z), so where two
    methods differ is in that distribution's shape (how many runs fail to learn), which a median hides."""
    from sb3_rap.experiments.report import bootstrap_intervals, rliable_modules

    library = rliable_modules()[0]
    return bootstrap_intervals(scores, lambda x: library.score_distributions(x, taus))


def score_distribution_figure(scores: dict[str, np.ndarray], ref: dict, path: Path, title: str) -> Path:
    """The score distributions of :func:`score_distribution` as a figure, with the random policy's and
    the best constant action's returns marked where given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import plot_utils

    values = np.concatenate([v.ravel() for v in scores.values()])
    low = min(values.min(), *(ref.get(k, np.inf) for k in ("random", "best_constant")))
    taus = np.linspace(low, values.max(), 101)
    profiles, intervals = score_distribution(scores, taus)
    label = {m: f"{m} ({len(v)} runs)" for m, v in scores.items()}
    fig, ax = plt.subplots(figsize=(7, 4.2))
    plot_utils.plot_performance_profiles(
        {label[m]: profiles[m] for m in scores},
        taus,
        {label[m]: intervals[m] for m in scores},
        ax=ax,
        colors={label[m]: plt.cm.tab10(i % 10) for i, m in enumerate(scores)},
        xlabel="final return (tau)",
        ylabel="",
    )
    for key, style in (("random", ":"), ("best_constant", "--")):
        if key in ref:
            ax.axvline(ref[key], color="grey", ls=style, lw=1, label=key.replace("_", " "))
    ax.legend(fontsize=8)
    ax.set_ylabel("fraction of runs with final > tau (95% CI)", fontsize=9)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def over_training_table(task_runs: list[dict], methods: list[str], final: dict[str, np.ndarray]) -> list[str]:
    """The mean return over a run's evaluations (the area under its learning curve: how soon it learns),
    and rliable's probability of improvement P(X > Y) over PixelSAC (the same SAC without an objective)
    of the final and of the mean returns, each with a 95% bootstrap interval. A reading of the same runs,
    beside the final returns, never instead of them."""
    means = {
        m: np.array([np.mean([p["return"] for p in r["curve"]]) for r in task_runs if r["method"] == m])[
            :, None
        ]
        for m in methods
    }
    points, intervals = median_and_iqm(means)
    base = "pixelsac" if "pixelsac" in methods else None
    lines = [
        "Over training: the mean return over each run's evaluations (the area under its learning curve)"
        + (
            ", and the probability that a run of the method ends (or averages) above a run of PixelSAC."
            if base
            else "."
        ),
        "",
        "| method | mean over evaluations (per seed) | median [95% CI] | IQM [95% CI] | P(final > PixelSAC) | P(mean > PixelSAC) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for m in methods:
        cells = []
        for frame in (final, means):
            if base is None or m == base:
                cells.append("")
                continue
            cells.append(improvement_cell(frame[m], frame[base]))
        lines.append(f"| {m} | {score_cells(m, means, points, intervals)} | {cells[0]} | {cells[1]} |")
    return [*lines, ""]


def logged_percentile(values, q: float = 50, axis=None):
    """The q-th percentile over the runs that logged a diagnostic (a run older than it reads NaN); NaN
    where none did."""
    with warnings.catch_warnings():  # an all-NaN slice is NaN, as it should be
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanpercentile(np.asarray(values, dtype=float), q, axis=axis)


def report(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = load_runs(out)
    refs = json.loads((out / "references.json").read_text()) if (out / "references.json").exists() else {}
    tasks = sorted({r["task"] for r in runs})
    lines = [f"# Learning benchmark: {out.name}", ""]
    for task in tasks:
        task_runs = [r for r in runs if r["task"] == task]
        methods = list(dict.fromkeys(r["method"] for r in task_runs))
        scores = {m: np.array([r["final"] for r in task_runs if r["method"] == m])[:, None] for m in methods}
        points, intervals = median_and_iqm(scores)
        ref = refs.get(task, {})
        seeds = sorted({r["seed"] for r in task_runs})
        lines += [
            (
                f"## {task} ({task_runs[0]['steps']} steps, seeds {seeds[0]}-{seeds[-1]}; random policy "
                f"{ref.get('random', float('nan')):.1f}, best constant action {ref.get('best_constant', float('nan')):.1f})"
            ),
            "",
            (
                "Diagnostics: medians over seeds at the last evaluation, of phi(s) on a replay batch of 256 "
                "(SB3's SAC has no encoder: its flattened observation)."
            ),
            "",
            "| method | final returns (per seed, in seed order) | median [95% CI] | IQM [95% CI] | eff. rank | mean cos | dim. std | mean \\|\\|z\\|\\|^2 |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for m in methods:
            ends = [r["curve"][-1] for r in task_runs if r["method"] == m]
            rank = logged_percentile([e.get("effective_rank", np.nan) for e in ends])
            cos = logged_percentile([e.get("mean_cosine", np.nan) for e in ends])
            std = logged_percentile([e.get("dimension_std", np.nan) for e in ends])
            norm2 = logged_percentile([e.get("squared_norm", np.nan) for e in ends])
            lines.append(
                f"| {m} | {score_cells(m, scores, points, intervals)} | {rank:.1f} | {cos:.2f} | {std:.2f} "
                f"| {norm2:.1f} |"
            )
        lines.append("")
        lines += over_training_table(task_runs, methods, scores)
        fig, axes = plt.subplots(1, 4, figsize=(22, 4.2))
        # distinct colours: tab10's up to 10 methods (tab20 pairs similar hues), tab20's up to 20
        cmap = plt.cm.tab10 if len(methods) <= 10 else plt.cm.tab20
        for colour, m in enumerate(methods):
            curves = [r["curve"] for r in task_runs if r["method"] == m]
            steps = [p["step"] for p in curves[0]]
            for ax, key in zip(axes, ("return", "effective_rank", "mean_cosine", "squared_norm")):
                values = np.array([[p.get(key, np.nan) for p in c][: len(steps)] for c in curves])
                colour_m = cmap(colour % cmap.N)
                ax.plot(steps, logged_percentile(values, 50, 0), label=m, color=colour_m)
                ax.fill_between(
                    steps,
                    logged_percentile(values, 25, 0),
                    logged_percentile(values, 75, 0),
                    alpha=0.15,
                    color=colour_m,
                )
        for key, ax in zip(("random", "best_constant"), (axes[0], axes[0])):
            if key in ref:
                ax.axhline(
                    ref[key],
                    color="grey",
                    ls=":" if key == "random" else "--",
                    lw=1,
                    label=key.replace("_", " "),
                )
        axes[0].set(title=f"{task}: eval return (median, IQR over seeds)", xlabel="agent steps")
        axes[1].set(title="effective rank of phi(s) on replay batches", xlabel="agent steps")
        axes[2].set(title="mean pairwise cosine of phi(s)", xlabel="agent steps")
        axes[3].set(title="mean ||phi(s)||^2 (log scale)", xlabel="agent steps", yscale="log")
        axes[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / f"curves_{task}.png", dpi=90)
        plt.close(fig)
        path = score_distribution_figure(
            scores, ref, out / f"scores_{task}.png", f"{task}: final returns over runs"
        )
        lines += [f"![score distributions]({path.name})", ""]
        lines += tsne_figure(out, task, methods)
    (out / "report.md").write_text("\n".join(lines))
    print("\n".join(lines))


def tsne_figure(out: Path, task: str, methods: list[str]) -> list[str]:
    """t-SNE of each method's saved model (first seed) on held-out footage, coloured by predicted Q."""
    import gymnasium as gym

    import sb3_rap.envs  # noqa: F401
    from sb3_rap.experiments.tsne import encode, plot_tsne, rollout, tsne

    first_models = {
        m: zips[0] for m in methods if (zips := sorted((out / "runs" / task / m).glob("seed*.zip")))
    }
    if not first_models:  # a state grid saves no models
        return []
    seed = json.loads((out / "grid.json").read_text())["seeds"][0]
    panels = {}
    for m, first in first_models.items():
        model = load_saved_model(first, m)
        env = gym.make(task, split="eval", **PIXEL_ENV.get(task, {}))
        observations, backgrounds = rollout(model, env, episodes=2, seed=seed)
        latents = encode(model, observations, backgrounds)
        panels[m] = (tsne(latents.embeddings, seed=0), latents)
    path = plot_tsne(panels, out / f"tsne_{task}.png")
    return [f"![t-SNE]({path.name})", ""]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("what", choices=("state", "pixels", "report", "scores"))
    parser.add_argument("--out", default="results/bench_learning/state")
    parser.add_argument("--tasks", nargs="+", help=f"default: {STATE_TASKS} / {PIXEL_TASKS}")
    parser.add_argument("--methods", nargs="+", help=f"default: {STATE_METHODS} / {PIXEL_METHODS}")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--steps", type=int, help="agent steps per run (default: 4000 state, 5000 pixels)")
    parser.add_argument("--eval-freq", type=int, default=1000)
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", nargs="*", default=[], help="key=value overrides for every method")
    parser.add_argument(
        "--trace",
        action="store_true",
        help="also write SB3's training log (<run>_trace/progress.csv) and the model at every evaluation",
    )
    parser.add_argument(
        "--record-updates",
        type=int,
        metavar="STEP",
        help="also record every update from agent step STEP on (<run>_updates.json; probe_updates.py)",
    )
    parser.add_argument(
        "--scores",
        nargs="+",
        metavar="'NAME: V1 V2 ...'",
        help="scores: finals by hand, the first the baseline",
    )
    parser.add_argument("--figure", type=Path, help="scores: also save their score distributions here")
    parser.add_argument(
        "--references", type=Path, help="scores: a grid's references.json; marks --tasks' random and constant"
    )
    args = parser.parse_args()
    if args.what == "scores":
        if not args.scores:
            parser.error("scores needs --scores 'name: v1 v2 ...' ...")
        if args.references and not args.tasks:
            parser.error("--references marks one task's random and constant returns: name it with --tasks")
        scores = parse_scores(args.scores)
        print("\n".join(compare_scores(scores)))
        if args.figure:
            ref = json.loads(args.references.read_text()) if args.references else {}
            ref = ref.get(args.tasks[0], {}) if args.tasks else {}
            title = f"{args.tasks[0]}: final returns over runs" if args.tasks else "final returns over runs"
            print(score_distribution_figure(scores, ref, args.figure, title))
        return
    if args.what == "report":
        report(Path(args.out))
        return
    pixels = args.what == "pixels"
    args.steps = args.steps or (5000 if pixels else 4000)
    tasks = args.tasks or list(PIXEL_TASKS if pixels else STATE_TASKS)
    methods = args.methods or list(PIXEL_METHODS if pixels else STATE_METHODS)
    base = with_overrides(PIXEL_KWARGS if pixels else STATE_KWARGS, args.set)
    env_kwargs, eval_kwargs = (PIXEL_ENV, dict(split="eval")) if pixels else ({}, {})
    run_grid(args, tasks, methods, base, env_kwargs, eval_kwargs)
    report(Path(args.out))


if __name__ == "__main__":
    main()
