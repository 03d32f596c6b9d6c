"""What to run: one :class:`RunSpec` per method x task x seed (x sweep value), and the options they share."""

from __future__ import annotations

import collections
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_rap.experiments.config import (
    ConfigError,
    assign,
    config_path,
    merge,
    parse_assignment,
    resolve_hyperparams,
)
from sb3_rap.validation import RUN_OPTIONS_RULES, check_arguments


@dataclass(frozen=True)
class RunSpec:
    """One training run.

    :param method: the run's label: the algorithm's name, or ``<algo>+<key>=<value>...`` for a sweep variant
    :param algo: the algorithm's name
    :param task: the env id
    :param seed: the seed of the model and the envs
    :param hyperparams: the checked config section: ``n_timesteps``, ``policy``, ``env_kwargs`` and the
        algorithm's keyword arguments
    """

    method: str
    algo: str
    task: str
    seed: int
    hyperparams: dict[str, Any] = field(hash=False)

    @property
    def run_id(self) -> str:
        """``<method>/<task>/seed_<seed>``, also the run's folder under ``runs/``"""
        return f"{self.method}/{self.task}/seed_{self.seed}"


@dataclass(frozen=True)
class RunOptions:
    """What every run of a grid shares.

    :param eval_freq: agent steps between evaluations on the ``split="eval"`` env (and one at the end)
    :param eval_episodes: episodes per evaluation
    :param checkpoint_freq: agent steps between checkpoints (model + replay buffer); None: ``eval_freq``;
        0: none
    :param diagnostics_freq: agent steps between metric diagnostics (RAP, MICo, DBC); None: ``eval_freq``;
        0: none
    :param device: torch device
    :param threads: torch threads per run (None: torch's default)
    :param progress_bar: SB3's progress bar for each run
    :param verbose: SB3 verbosity of each run
    :param status_interval: seconds between updates of a running run's ``status.json`` and the grid's
        ``index.csv``
    """

    eval_freq: int = 10_000
    eval_episodes: int = 10
    checkpoint_freq: int | None = None
    diagnostics_freq: int | None = None
    device: str = "auto"
    threads: int | None = None
    progress_bar: bool = False
    verbose: int = 0

    def __post_init__(self) -> None:
        check_arguments(type(self).__name__, RUN_OPTIONS_RULES, vars(self))

    status_interval: float = 10.0


def parse_sweep(items: Sequence[str]) -> list[dict[str, Any]]:
    """Sweep values ``key=[v1, v2]`` (dotted keys for nested mappings); several keys make their product.

    :param items: the ``key=[values]`` strings
    :return: one assignment ``{dotted_key: value}`` per combination (one empty one for no sweep)
    :raises ConfigError: for a value that is not a non-empty YAML list
    """
    keys, values = [], []
    for item in items:
        key, options = parse_assignment(item, "--sweep")
        if not isinstance(options, list) or not options:
            raise ConfigError(f"--sweep {item!r}: give the values as a YAML list, e.g. {key}=[0.1, 0.5]")
        keys.append(key)
        values.append(options)
    return [dict(zip(keys, combo)) for combo in itertools.product(*values)]


def variant_label(algo: str, assignment: Mapping[str, Any]) -> str:
    """:return: ``algo`` for no assignment, else ``algo+key=value+...`` (values as compact JSON)
    :raises ConfigError: for a value with a ``/`` (the label names a folder)"""
    parts = [f"{key}={json.dumps(value, separators=(',', ':'))}" for key, value in assignment.items()]
    label = "+".join([algo, *parts])
    if "/" in label:
        raise ConfigError(f"--sweep value in {label!r}: the label names a folder and cannot contain '/'")
    return label


def expand_grid(
    methods: Sequence[str],
    tasks: Sequence[str],
    seeds: Sequence[int],
    conf_dir: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    sweep: Sequence[str] = (),
    timesteps: int | None = None,
    overrides_where: str = "--set/--sweep/--timesteps",
) -> list[RunSpec]:
    """Resolve and check every run's hyperparameters before anything runs.

    :param methods: algorithm names
    :param tasks: env ids
    :param seeds: seeds
    :param conf_dir: folder of the ``<algo>.yml`` files (default: each algorithm's registered file)
    :param overrides: keys that replace the files' values in every run (e.g. from ``--set``)
    :param sweep: ``key=[values]`` items, see :func:`parse_sweep`
    :param timesteps: agent steps per run, replacing ``n_timesteps``
    :param overrides_where: where overrides, sweep and timesteps come from, for error messages
    :return: the runs, method-major
    :raises ConfigError: naming the file (or option) and the key of the first problem
    """
    if not methods or not tasks or not seeds:
        raise ConfigError("give at least one method, one task and one seed")
    specs = []
    for algo, task, assignment in itertools.product(methods, tasks, parse_sweep(sweep)):
        extra = merge({}, overrides or {})
        for key, value in assignment.items():
            assign(extra, key, value)
        if timesteps is not None:
            extra["n_timesteps"] = timesteps
        hyperparams = resolve_hyperparams(algo, task, config_path(algo, conf_dir), extra, overrides_where)
        if "n_timesteps" not in hyperparams:
            raise ConfigError(
                f"{config_path(algo, conf_dir)}: {task}: no n_timesteps; add it or give --timesteps"
            )
        specs += [
            RunSpec(variant_label(algo, assignment), algo, task, int(seed), hyperparams) for seed in seeds
        ]
    counts = collections.Counter(s.run_id for s in specs)
    repeated = sorted(run_id for run_id, n in counts.items() if n > 1)
    if repeated:
        raise ConfigError(f"runs named twice (a method, task or seed given twice?): {', '.join(repeated)}")
    return specs
