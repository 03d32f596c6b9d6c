"""Probe: branch a run at one agent step and continue it under different settings, from the same state.

A seed's final return is chaotic in the numerics (docs/learning.md 1z), so two runs of different arms
are not pairs. This probe trains one run of the learning benchmark (its kwargs, env and evaluation) to
``--branch-at`` agent steps, checkpoints it whole (model, optimisers, the objective's running moments,
the replay buffer), then continues copies of that one state to ``--steps`` under each ``--branches``
setting, ``--repeats`` times with different random seeds. Each branch is evaluated on the held-out
footage every ``--eval-freq`` steps as the benchmark does. The spread of one setting's repeats is the
noise floor for the difference between settings.

A branch is ``name:key=value,key=value``: each key an attribute of the model's objective or of the
model (``off:rap_coef=0`` switches the RAP term off from the branch point on); ``name:`` continues
unchanged. Results are ``<out>/<task>/<method>/seed<k>/<branch>_r<r>.json``; a rerun skips what exists.
``--report`` reads them: per seed the trunk's return and each branch's; per seed whose branches all ended,
D = the mean final of each branch setting minus the first one of ``--branches``, with the one-sided Wilcoxon
signed-rank test over seeds of D > 0, and the noise floor (the spread of one setting's repeats); and a
figure of every branch from its trunk, ``<out>/<task>/<method>/branches.png``.

    python benchmarks/probe_branch.py --out results/probe_branch --seeds 110 111 \\
        --branches "rap:" "off:rap_coef=0" --repeats 2
    python benchmarks/probe_branch.py --out results/probe_branch --branches "rap:" "off:rap_coef=0" --report
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from bench_learning import (
    PIXEL_ENV,
    PIXEL_KWARGS,
    STATE_KWARGS,
    evaluation_point,
    make_model,
    method_spec,
)
from sb3_rap.experiments.config import parse_assignment
from sb3_rap.files import read_json, write_json


def parse_branch(spec: str) -> tuple[str, dict]:
    """``"off:rap_coef=0,reward_coef=0"`` -> ``("off", {"rap_coef": 0, "reward_coef": 0})``."""
    name, sep, items = spec.partition(":")
    if not sep or not name:
        raise SystemExit(f"--branches wants 'name:key=value,...' ('name:' for no change), got {spec!r}")
    return name, dict(parse_assignment(item, "branch") for item in items.split(",") if item)


def apply_settings(model, settings: dict) -> None:
    """Set each key on the model's objective and on the model, wherever the attribute exists."""
    targets = [t for t in (getattr(model, "objective", None), model) if t is not None]
    for key, value in settings.items():
        owners = [t for t in targets if hasattr(t, key)]
        if not owners:
            raise SystemExit(f"branch key {key!r} is neither an attribute of the objective nor of the model")
        for owner in owners:
            setattr(owner, key, value)


def learn_evaluating(model, until: int, eval_freq: int, eval_env, episodes: int) -> list[dict]:
    """``model.learn`` on to agent step ``until``, evaluating at each multiple of ``eval_freq``."""
    curve = []
    while model.num_timesteps < until:
        chunk = min(eval_freq - model.num_timesteps % eval_freq, until - model.num_timesteps)
        model.learn(chunk, reset_num_timesteps=False)
        if model.num_timesteps % eval_freq == 0 or model.num_timesteps == until:
            curve.append(evaluation_point(model, eval_env, episodes))
    return curve


def run_seed(job: dict) -> list[dict]:
    """The trunk of one seed (once), then every branch and repeat not written yet."""
    import gymnasium as gym
    import torch as th

    import sb3_rap.envs  # noqa: F401  (registers the ids)
    from sb3_rap.callbacks.checkpoint import latest_checkpoint, load_checkpoint, save_checkpoint
    from sb3_rap.experiments.methods import method_class

    th.set_num_threads(1)
    folder = Path(job["folder"])
    env_kwargs = job["env_kwargs"]
    make_env = lambda **extra: gym.make(job["task"], **env_kwargs, **extra)
    eval_env = make_env(**job["eval_env_kwargs"])
    trunk = folder / "trunk"
    if latest_checkpoint(trunk) is None:
        start = time.time()
        model = make_model(job["method"], make_env(), job["seed"], job["kwargs"])
        model.learn(job["branch_at"])
        result = {"seconds": time.time() - start, **evaluation_point(model, eval_env, job["episodes"])}
        write_json(folder / "trunk.json", result)  # first: a checkpoint without it would never write it
        save_checkpoint(model, trunk)
    algo = method_class(method_spec(job["method"])[0])
    results = []
    for name, settings in job["branches"]:
        for repeat in range(1, job["repeats"] + 1):
            out = folder / f"{name}_r{repeat}.json"
            if out.exists():
                continue
            start = time.time()
            model = load_checkpoint(algo, latest_checkpoint(trunk), make_env(), device="cpu")
            apply_settings(model, settings)
            model.set_random_seed(1000 * job["seed"] + repeat)
            curve = learn_evaluating(model, job["steps"], job["eval_freq"], eval_env, job["episodes"])
            result = {
                **{k: job[k] for k in ("task", "method", "seed", "branch_at", "steps")},
                "branch": name,
                "settings": settings,
                "repeat": repeat,
                "curve": curve,
                "final": curve[-1]["return"],
                "seconds": time.time() - start,
            }
            write_json(out, result)
            print(
                f"{job['task']} {job['method']} seed {job['seed']} {name} r{repeat}: "
                f"final {result['final']:.1f} ({result['seconds']:.0f}s)",
                flush=True,
            )
            results.append(result)
    return results


def load_seeds(folder: Path) -> dict[int, tuple[dict, dict[str, list[dict]]]]:
    """seed -> (its trunk's point, branch name -> its repeats' results in repeat order)."""
    seeds = {}
    for trunk in sorted(folder.glob("seed*/trunk.json")):
        branches: dict[str, list[dict]] = {}
        for path in sorted(trunk.parent.glob("*_r*.json")):
            result = read_json(path)
            branches.setdefault(result["branch"], []).append(result)
        for repeats in branches.values():
            repeats.sort(key=lambda r: r["repeat"])
        seeds[int(trunk.parent.name.removeprefix("seed"))] = (read_json(trunk), branches)
    return seeds


def differences(seeds: dict, names: list[str], repeats: int) -> tuple[dict[str, list[float]], list[float]]:
    """Over the seeds whose branches all ended: each setting's D (its mean final minus the first
    setting's) per seed, and the noise floor, ``max - min`` of one setting's repeats, per seed and setting."""
    complete = [b for _, b in seeds.values() if all(len(b.get(n, [])) >= repeats for n in names)]
    mean = lambda runs: float(np.mean([r["final"] for r in runs]))
    d = {n: [mean(b[n]) - mean(b[names[0]]) for b in complete] for n in names[1:]}
    floor = [float(np.ptp([r["final"] for r in b[n]])) for b in complete for n in names]
    return d, floor


def report(folder: Path, order: list[str]) -> list[str]:
    """The per-seed table and the reading of :func:`differences`, the first setting of ``order`` the
    baseline (settings found that ``order`` does not name after it); draws ``branches.png`` in ``folder``."""
    from scipy.stats import wilcoxon

    seeds = load_seeds(folder)
    if not seeds:
        raise SystemExit(f"no trunk.json under {folder}: run the probe first")
    names = list(dict.fromkeys(order + sorted(n for _, b in seeds.values() for n in b)))
    repeats = max(len(r) for _, b in seeds.values() for r in b.values())
    lines = [f"| seed | step {next(iter(seeds.values()))[0]['step']} | " + " | ".join(names) + " |"]
    lines.append("| --- " * (len(names) + 2) + "|")
    for seed, (trunk, branches) in seeds.items():
        cells = [", ".join(f"{r['final']:.1f}" for r in branches.get(n, [])) for n in names]
        lines.append(f"| {seed} | {trunk['return']:.1f} | " + " | ".join(cells) + " |")
    d, floor = differences(seeds, names, repeats)
    if not floor:
        lines.append(f"\nno seed has all of {names} ended with {repeats} repeats yet")
    for name, values in d.items() if floor else ():
        test = wilcoxon(values, alternative="greater") if len(values) > 1 and any(values) else None
        p = f", one-sided Wilcoxon p {test.pvalue:.3f}" if test else ""
        lines.append(
            f"\nD ({name} - {names[0]}) over {len(values)} seeds: {', '.join(f'{v:.1f}' for v in values)}; "
            f"median {np.median(values):.1f}{p}"
        )
    if floor:
        lines.append(f"noise floor (one setting's repeats, max - min): median {np.median(floor):.1f}")
    lines.append(f"![branches]({plot_branches(seeds, names, folder / 'branches.png').name})")
    return lines


def plot_branches(seeds: dict, names: list[str], path: Path) -> Path:
    """One panel per seed: the trunk's return at the branch point and each branch's evaluations after it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(seeds), figsize=(3.2 * len(seeds), 3.2), sharey=True, squeeze=False)
    colours = dict(zip(names, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    for ax, (seed, (trunk, branches)) in zip(axes[0], seeds.items()):
        for name in names:  # the legend in --branches order
            for run in branches.get(name, []):
                steps = [trunk["step"]] + [p["step"] for p in run["curve"]]
                returns = [trunk["return"]] + [p["return"] for p in run["curve"]]
                label = name if run["repeat"] == 1 else None
                style = "o-" if run["repeat"] == 1 else "s--"  # a setting's repeats: one colour
                ax.plot(steps, returns, style, color=colours[name], alpha=0.8, label=label)
        ax.set(title=f"seed {seed}", xlabel="agent steps")
    axes[0][0].set_ylabel("held-out return (10 episodes)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"{path.parent.parent.name} {path.parent.name}: branches from one checkpoint", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, default=Path("results/probe_branch"))
    parser.add_argument("--task", default="PixelPendulum-natural-v0")
    parser.add_argument("--method", default="rapsac", help="a bench_learning method label")
    parser.add_argument("--seeds", nargs="+", type=int, help="seeds to run (not with --report)")
    parser.add_argument("--branch-at", type=int, default=4000, help="agent step of the branch point")
    parser.add_argument("--steps", type=int, default=5000, help="agent steps at a branch's end")
    parser.add_argument("--eval-freq", type=int, default=500)
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--branches", nargs="+", default=["same:"], help="name:key=value,...")
    parser.add_argument("--repeats", type=int, default=2, help="random seeds per branch")
    parser.add_argument("--workers", type=int, default=1, help="seeds run at once")
    parser.add_argument("--report", action="store_true", help="read what --out holds for --task and --method")
    args = parser.parse_args()
    if args.report:
        order = [parse_branch(b)[0] for b in args.branches]
        print("\n".join(report(args.out / args.task / args.method, order)))
        return
    if not args.seeds:
        parser.error("--seeds is needed to run (or --report to read)")
    if not 0 < args.branch_at < args.steps:
        parser.error(f"want 0 < --branch-at < --steps, got {args.branch_at} and {args.steps}")
    pixels = args.task in PIXEL_ENV
    jobs = [
        dict(
            task=args.task,
            method=args.method,
            seed=seed,
            branch_at=args.branch_at,
            steps=args.steps,
            eval_freq=args.eval_freq,
            episodes=args.episodes,
            branches=[parse_branch(b) for b in args.branches],
            repeats=args.repeats,
            kwargs=PIXEL_KWARGS if pixels else STATE_KWARGS,
            env_kwargs=PIXEL_ENV.get(args.task, {}),
            eval_env_kwargs=dict(split="eval") if pixels else {},
            folder=str(args.out / args.task / args.method / f"seed{seed}"),
        )
        for seed in args.seeds
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        for _ in pool.map(run_seed, jobs):
            pass


if __name__ == "__main__":
    main()
