"""Command line of sb3-rap (installed as sb3-rap; also python -m sb3_rap.cli):

  demo          train RAPSAC on a distracted DMC task for a short budget and evaluate it
  run           methods x tasks x seeds (x sweep values) into a results folder, locally or on Ray
  report        tables (Table 1 layout, IQM with bootstrap intervals) and learning curves of a results folder
  tsne          t-SNE of the latent space of runs of a results folder (paper App. E)
  check-config  check zoo_configs files (keys, types and values)

sb3-rap <command> --help lists a command's options. See docs/experiments.md.
"""

from __future__ import annotations

import argparse
import functools
from collections.abc import Callable
from pathlib import Path

from sb3_rap.algos.registry import ALGORITHMS
from sb3_rap.experiments.demo import DEMO_ENV
from sb3_rap.validation import POSITIVE_INT, RUNNER_RULES, Rule, check_arguments

Command = Callable[[argparse.Namespace], object]


def _errors_as_messages(command: Command) -> Command:
    """Bad input (a config error, a missing file, a bad value, an unknown env id) ends the command with its
    message, exit 1."""

    @functools.wraps(command)
    def wrapped(args: argparse.Namespace) -> object:
        import gymnasium.error

        try:
            return command(args)
        except (ValueError, FileNotFoundError, gymnasium.error.Error) as exc:  # gym's: an unknown env id
            raise SystemExit(f"sb3-rap {args.command}: error: {exc}") from exc

    return wrapped


def _check_options(args: argparse.Namespace, rules: dict[str, Rule]) -> None:
    """Check command-line values with the rules of what takes them, the message naming the option."""
    flags = {name: "--" + name.replace("_", "-") for name in rules}
    check_arguments(
        "",
        {flags[name]: rule for name, rule in rules.items()},
        {flags[name]: getattr(args, name) for name in rules},
    )


@_errors_as_messages
def demo(args: argparse.Namespace) -> dict:
    """Train RAPSAC on a distracted DMC task for a short budget, evaluate it on the held-out
    footage, print the result and save model + result under ``args.out``."""
    _check_options(args, {"timesteps": POSITIVE_INT, "eval_episodes": POSITIVE_INT})
    from sb3_rap.experiments.demo import run_demo

    return run_demo(
        env_id=args.env,
        timesteps=args.timesteps,
        learning_starts=args.learning_starts,
        image_size=args.image_size,
        eval_episodes=args.eval_episodes,
        seed=args.seed,
        bf16=args.bf16,
        out=args.out,
    )


def _split(text: str | None) -> list[str]:
    return [item.strip() for item in (text or "").split(",") if item.strip()]


def _grid_args(args: argparse.Namespace) -> dict:
    """The grid of a run command; with ``--resume``, the one saved in the folder (see ``grid_file``)."""
    from sb3_rap.experiments.grid_file import GRID_DEFAULTS, resolve_grid

    given = {key: getattr(args, key) for key in GRID_DEFAULTS}
    for key in ("methods", "tasks"):
        given[key] = None if given[key] is None else _split(given[key])
    if args.seeds is not None:
        try:
            given["seeds"] = [int(seed) for seed in _split(args.seeds)]
        except ValueError:
            raise ValueError(f"--seeds must be comma-separated integers, got {args.seeds!r}") from None
    return resolve_grid(given, args.out, args.resume)


@_errors_as_messages
def run(args: argparse.Namespace) -> list[dict]:
    """Expand and check the grid, save it, run it, print the index; exit 1 if a run failed."""
    from sb3_rap.experiments.grid_file import grid_specs, save_grid
    from sb3_rap.experiments.runner import run_grid
    from sb3_rap.experiments.spec import RunOptions

    grid = _grid_args(args)
    specs = grid_specs(grid)
    _check_options(args, RUNNER_RULES)
    options = RunOptions(  # checked: nothing is written before every run and option is
        eval_freq=grid["eval_freq"],
        eval_episodes=grid["eval_episodes"],
        checkpoint_freq=grid["checkpoint_freq"],
        diagnostics_freq=grid["diagnostics_freq"],
        device=args.device,
        threads=args.threads,
        progress_bar=args.progress_bar,
        verbose=args.verbose,
    )
    out = Path(args.out)
    save_grid(grid, out)
    print(f"{len(specs)} runs into {out} ({args.backend} backend)")
    statuses = run_grid(
        specs,
        options,
        out,
        backend=args.backend,
        workers=args.workers,
        ray_address=args.ray_address,
        cpus_per_run=args.cpus_per_run,
        resume=args.resume,
    )
    failed = [s for s in statuses if s["status"] != "done"]
    print(f"{len(statuses) - len(failed)} of {len(statuses)} runs done; index: {out / 'index.csv'}")
    if failed:
        raise SystemExit(f"{len(failed)} run(s) failed: see {out / 'index.csv'} and each run's error.txt")
    return statuses


@_errors_as_messages
def report(args: argparse.Namespace) -> dict:
    """Write and print the report of a results folder."""
    from sb3_rap.experiments.report import write_report

    paths = write_report(args.out, reps=args.reps, seed=args.seed)
    print(paths["table.md"].read_text())
    print("\n".join(f"wrote {path}" for path in paths.values()))
    return paths


@_errors_as_messages
def tsne(args: argparse.Namespace) -> Path:
    """Write the t-SNE figure of runs of a results folder."""
    from sb3_rap.experiments.tsne import tsne_from_results

    methods = _split(args.methods)
    path = tsne_from_results(args.out, args.task, methods, args.seed, args.episodes, args.model, args.png)
    print(f"wrote {path}")
    return path


@_errors_as_messages
def check_config(args: argparse.Namespace) -> None:
    """Check every section of each config file."""
    from sb3_rap.experiments.config import check_file

    for path in args.files:
        print(f"{path}: {len(check_file(path))} sections ok")


class _HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Descriptions as written; an option's default after its help, unless it has none (None, off, [])."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or action.default == []:
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sb3-rap",
        formatter_class=_HelpFormatter,
        description="RAP and its peers on Stable-Baselines3: a demo, experiment grids, reports, t-SNE and "
        "config checks.",
        epilog="sb3-rap <command> --help lists a command's options; docs/experiments.md has the details.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="command")
    add_parser = functools.partial(sub.add_parser, formatter_class=_HelpFormatter)
    p = add_parser(
        "demo",
        help="train RAPSAC on a distracted DMC task (short budget) and evaluate it",
        description="Train RAPSAC on a distracted DMC task for a short budget, evaluate it on\n"
        "the held-out footage (split eval) beside a random policy, save the model,\n"
        "result.json, a training curve (curve.png) and a clip (episode.gif).",
    )
    p.add_argument("--env", default=DEMO_ENV, help="registered env id (docs/envs.md)")
    p.add_argument("--timesteps", type=int, default=1000, help="agent steps (x action repeat = env frames)")
    p.add_argument(
        "--learning-starts", type=int, default=250, help="agent steps collected before the first update"
    )
    p.add_argument("--image-size", type=int, default=84, help="rendered frames are N x N pixels")
    p.add_argument("--eval-episodes", type=int, default=3, help="evaluation episodes on the held-out footage")
    p.add_argument("--seed", type=int, default=0, help="seed of the model and the envs")
    p.add_argument(
        "--bf16",
        action=argparse.BooleanOptionalAction,
        default="auto",
        help="bf16 autocast for the updates (--no-bf16: the fp32 reference; auto: bf16 where the CPU has "
        "AMX or AVX512-BF16 or the GPU bf16, fp32 elsewhere)",
    )
    p.add_argument(
        "--out", default="results/demo", help="folder for rapsac.zip, result.json, curve.png and episode.gif"
    )
    p.set_defaults(func=demo)

    p = add_parser("run", help="train methods x tasks x seeds into a results folder")
    p.add_argument("--methods", help=f"comma-separated algorithms: {','.join(ALGORITHMS)}")
    p.add_argument("--tasks", help="comma-separated env ids, e.g. DMC-cartpole-swingup-natural-v0")
    p.add_argument("--seeds", help="comma-separated seeds (default: 0)")
    p.add_argument("--timesteps", type=int, help="agent steps per run (default: the config's n_timesteps)")
    p.add_argument("--out", required=True, help="results folder")
    p.add_argument("--conf-dir", help="folder of <algo>.yml configs (default: the project's zoo_configs/)")
    p.add_argument("--overrides", help="YAML file of hyperparameters that replace the configs' in every run")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="replace a hyperparameter in every run (dotted keys, YAML values), e.g. "
        "env_kwargs.image_size=32; repeatable",
    )
    p.add_argument(
        "--sweep",
        action="append",
        metavar="KEY=[V1,V2]",
        help="run each value (a YAML list) as its own method, labelled algo+KEY=V; repeatable",
    )
    p.add_argument("--eval-freq", type=int, help="agent steps between evaluations (default: 10000)")
    p.add_argument("--eval-episodes", type=int, help="episodes per evaluation (default: 10)")
    p.add_argument(
        "--checkpoint-freq", type=int, help="agent steps between checkpoints (default: --eval-freq; 0: none)"
    )
    p.add_argument(
        "--diagnostics-freq",
        type=int,
        help="agent steps between metric diagnostics (default: --eval-freq; 0: none)",
    )
    p.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="local: this machine (--workers processes); ray: a Ray cluster",
    )
    p.add_argument("--workers", type=int, default=1, help="local backend: runs at once (processes)")
    p.add_argument("--ray-address", help="Ray cluster to join, e.g. auto (default: start a local one)")
    p.add_argument("--cpus-per-run", type=float, default=1.0, help="Ray backend: CPUs reserved per run")
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip done runs, continue the others from their checkpoints, with the grid and "
        "options saved in <out>/grid.yaml (giving a different value is an error)",
    )
    p.add_argument("--device", default="auto", help="torch device of each run (auto: CUDA when there is one)")
    p.add_argument("--threads", type=int, help="torch threads per run (default: torch's)")
    p.add_argument(
        "--progress-bar",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="a progress bar per run (one over the runs with several workers or Ray)",
    )
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity of each run: 0, 1 or 2")
    p.set_defaults(func=run)

    p = add_parser("report", help="tables and learning curves of a results folder (into <out>/report)")
    p.add_argument("out", help="results folder")
    p.add_argument("--reps", type=int, default=2000, help="bootstrap resamples of the IQM intervals")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    p.set_defaults(func=report)

    p = add_parser("tsne", help="t-SNE of the latent space of runs, coloured by background and by Q")
    p.add_argument("out", help="results folder")
    p.add_argument("--task", required=True, help="env id of the runs")
    p.add_argument("--methods", required=True, help="comma-separated run labels, e.g. rapsac,micosac,dbcsac")
    p.add_argument("--seed", type=int, default=0, help="the runs' seed")
    p.add_argument("--episodes", type=int, default=4, help="evaluation-split episodes per model")
    p.add_argument(
        "--model",
        choices=["final", "best"],
        default="final",
        help="the run's final model or its best evaluated one",
    )
    p.add_argument("--png", help="output file (default <out>/report/tsne_<task>_seed<seed>.png)")
    p.set_defaults(func=tsne)

    p = add_parser("check-config", help="check zoo_configs/<algo>.yml files (keys, types and values)")
    p.add_argument(
        "files", nargs="+", metavar="FILE", help="config files named <algo>.yml, e.g. zoo_configs/rapsac.yml"
    )
    p.set_defaults(func=check_config)
    return parser


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    args.func(args)


if __name__ == "__main__":
    main()
