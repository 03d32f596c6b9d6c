"""A run's ``config.yaml``: what it was started with, read back for resume and t-SNE."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from sb3_rap.callbacks.checkpoint import latest_checkpoint
from sb3_rap.experiments.layout import RunFolder, run_folder
from sb3_rap.experiments.spec import RunOptions, RunSpec
from sb3_rap.experiments.status import spec_record
from sb3_rap.files import atomic_write

# The options a run's results depend on: a resumed run must keep them.
RESULT_OPTIONS = ("eval_freq", "eval_episodes", "checkpoint_freq", "diagnostics_freq")


def write_config(folder: RunFolder, spec: RunSpec, options: RunOptions) -> None:
    """:param folder: the run's folder
    :param spec: the run, written to ``config.yaml`` with ``options``"""
    data = json.loads(
        json.dumps({**spec_record(spec), "hyperparams": spec.hyperparams, "options": vars(options)})
    )
    atomic_write(folder.config, lambda f: f.write(yaml.safe_dump(data, sort_keys=False).encode()))


def read_spec(folder: RunFolder) -> RunSpec:
    """:param folder: a run's folder
    :return: the run, from its ``config.yaml``"""
    config = yaml.safe_load(folder.config.read_text())
    return RunSpec(
        config["method"], config["algo"], config["task"], int(config["seed"]), config["hyperparams"]
    )


def resume_conflict(spec: RunSpec, options: RunOptions, out: str | Path) -> str | None:
    """:param spec: a run to resume
    :param options: the options it would resume with
    :param out: the results folder
    :return: what differs from the run's ``config.yaml`` (hyperparameters, ``RESULT_OPTIONS``), for a run
        that would continue from a checkpoint; else None"""
    folder = run_folder(out, spec.method, spec.task, spec.seed)
    status = folder.read_status()
    if status is None or status["status"] == "done" or latest_checkpoint(folder.checkpoints) is None:
        return None
    saved = yaml.safe_load(folder.config.read_text())
    then = {"hyperparams": saved["hyperparams"], **{key: saved["options"][key] for key in RESULT_OPTIONS}}
    now = {"hyperparams": spec.hyperparams, **{key: getattr(options, key) for key in RESULT_OPTIONS}}
    now = json.loads(json.dumps(now))  # as config.yaml holds it (tuples as lists)
    changed = [f"{key} {now[key]!r} (was {then[key]!r})" for key in now if now[key] != then[key]]
    return f"{spec.run_id}: {', '.join(changed)}" if changed else None
