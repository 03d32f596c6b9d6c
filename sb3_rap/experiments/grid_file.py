"""The grid of ``sb3-rap run`` saved in its results folder (``grid.yaml``): the runs and the options their
results depend on, so that ``--resume`` continues every run as it was started."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from sb3_rap.experiments.config import merge, parse_assignments, read_yaml
from sb3_rap.experiments.spec import RunSpec, expand_grid
from sb3_rap.files import atomic_write

GRID_FILE = "grid.yaml"
# What the runs and their evaluations depend on, with the command line's defaults (None: not given).
GRID_DEFAULTS: dict[str, Any] = {
    "methods": None,
    "tasks": None,
    "seeds": [0],
    "timesteps": None,
    "conf_dir": None,
    "overrides": None,
    "set": [],
    "sweep": [],
    "eval_freq": 10_000,
    "eval_episodes": 10,
    "checkpoint_freq": None,
    "diagnostics_freq": None,
}


def option_name(key: str) -> str:
    """:return: the command-line option of a grid key, e.g. ``--eval-freq``"""
    return "--" + key.replace("_", "-")


def resolve_grid(given: dict[str, Any], out: str | Path, resume: bool) -> dict[str, Any]:
    """The grid to run: the one saved in ``out`` when resuming, else the values given over the defaults.

    :param given: a value per key of ``GRID_DEFAULTS``, None where the command line did not give it
    :param out: the results folder
    :param resume: continue the grid saved in ``out`` (without one: start the given grid, resuming its runs)
    :return: a value for every key of ``GRID_DEFAULTS``
    :raises ValueError: when resuming with a value that differs from the saved one (naming the option), or
        for a new grid without methods or tasks
    :raises FileNotFoundError: when resuming without a saved grid and without ``methods``
    """
    path = Path(out) / GRID_FILE
    given = {key: given.get(key) for key in GRID_DEFAULTS}
    if resume and path.is_file():
        saved = read_yaml(path)
        # a grid.yaml written before the options were saved holds the runs only: options come from `given`
        grid = {key: saved.get(key, _or_default(key, value)) for key, value in given.items()}
        changed = [
            f"{option_name(key)} {value!r} differs from the saved {grid[key]!r}"
            for key, value in given.items()
            if value is not None and value != grid[key]
        ]
        if changed:
            raise ValueError(
                f"{path}: a resumed grid keeps the options it was started with: {'; '.join(changed)} "
                "(leave them out to resume, or give a new --out)"
            )
        return grid
    if resume and given["methods"] is None:
        raise FileNotFoundError(f"{path}: nothing to resume; give --methods, --tasks and --seeds")
    missing = [option_name(key) for key in ("methods", "tasks") if given[key] is None]
    if missing:
        raise ValueError(f"give {' and '.join(missing)} (comma-separated), e.g. --methods rapsac,pixelsac")
    return {key: _or_default(key, value) for key, value in given.items()}


def _or_default(key: str, value: Any) -> Any:
    return GRID_DEFAULTS[key] if value is None else value


def save_grid(grid: dict[str, Any], out: str | Path) -> Path:
    """:param grid: from :func:`resolve_grid`
    :param out: the results folder
    :return: ``out/grid.yaml``, written"""
    path = Path(out) / GRID_FILE
    atomic_write(path, lambda f: f.write(yaml.safe_dump(grid, sort_keys=False).encode()))
    return path


def grid_specs(grid: dict[str, Any]) -> list[RunSpec]:
    """The runs of a grid, checked before anything is written.

    :param grid: from :func:`resolve_grid`
    :return: its runs: the ``overrides`` file, then ``set``, merged over each config section (all checked)
    :raises ValueError: for an overrides file that is not a mapping, or a bad run (see ``expand_grid``)"""
    overrides = read_yaml(grid["overrides"]) if grid["overrides"] else {}
    if not isinstance(overrides, dict):
        raise ValueError(  # noqa: TRY004 - a file's content, the documented error
            f"{grid['overrides']}: expected a mapping of hyperparameters to override"
        )
    overrides = merge(overrides, parse_assignments(grid["set"]))
    sources = [grid["overrides"], grid["set"] and "--set", grid["sweep"] and "--sweep"]
    return expand_grid(
        grid["methods"],
        grid["tasks"],
        grid["seeds"],
        conf_dir=grid["conf_dir"],
        overrides=overrides,
        sweep=grid["sweep"],
        timesteps=grid["timesteps"],
        overrides_where=" / ".join(filter(None, sources)) or "--timesteps",
    )
