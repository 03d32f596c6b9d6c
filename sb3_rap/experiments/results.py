"""Read a results folder (see :mod:`sb3_rap.experiments.layout`) into pandas tables."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from sb3_rap.experiments.layout import INDEX, run_folders
from sb3_rap.files import atomic_write, read_jsonl

INDEX_COLUMNS = [
    "run_id",
    "method",
    "algo",
    "task",
    "seed",
    "status",
    "agent_steps",
    "n_timesteps",
    "final_mean",
    "seconds",
    "resumed_from",
    "error",
]
EVALUATION_COLUMNS = ["method", "task", "seed", "agent_steps", "env_frames", "mean", "std", "episodes"]


def load_index(out: str | Path) -> pd.DataFrame:
    """:param out: the results folder
    :return: one row per run (``INDEX_COLUMNS``), from the runs' status files"""
    rows = [folder.read_status() for folder in run_folders(out)]
    return pd.DataFrame(rows, columns=INDEX_COLUMNS)


def write_index(out: str | Path) -> Path:
    """:param out: the results folder
    :return: ``out/index.csv``, rewritten (atomically) from the runs' status files"""
    path = Path(out) / INDEX
    text = load_index(out).to_csv(index=False)
    atomic_write(path, lambda f: f.write(text.encode()))
    return path


def load_evaluations(out: str | Path, done_only: bool = True) -> pd.DataFrame:
    """:param out: the results folder
    :param done_only: only runs whose status is ``done``
    :return: one row per evaluation (``EVALUATION_COLUMNS``; ``mean`` and ``std`` over its episodes)"""
    rows = []
    for folder in run_folders(out):
        status = folder.read_status()
        assert status is not None  # run_folders lists the folders that have a status
        if done_only and status["status"] != "done":
            continue
        for row in read_jsonl(folder.evaluations):
            rows.append(
                {
                    "method": status["method"],
                    "task": status["task"],
                    "seed": status["seed"],
                    "agent_steps": row["agent_steps"],
                    "env_frames": row["env_frames"],
                    "mean": row["mean"],
                    "std": row["std"],
                    "episodes": len(row["returns"]),
                }
            )
    return pd.DataFrame(rows, columns=EVALUATION_COLUMNS)


def final_returns(evaluations: pd.DataFrame) -> pd.DataFrame:
    """:param evaluations: from :func:`load_evaluations`
    :return: each run's last evaluation (method, task, seed, agent_steps, env_frames, mean, ...)"""
    last = evaluations.sort_values("agent_steps").groupby(["method", "task", "seed"], sort=False).tail(1)
    return last.sort_values(["task", "method", "seed"]).reset_index(drop=True)
