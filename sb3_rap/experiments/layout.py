"""Where a results folder keeps what::

<out>/grid.yaml                                  the grid and options of `sb3-rap run`, for --resume
<out>/index.csv                                  one row per run, kept current: status, steps, return, error
<out>/runs/<method>/<task>/seed_<seed>/
    config.yaml          the run: algorithm, task, seed, resolved hyperparameters, options
    status.json          running | done | failed, agent steps, seconds, error
    evaluations.jsonl    one line per evaluation (agent_steps, env_frames, mean, std, returns, lengths)
    logs/from_<step>/progress.csv   SB3's training log, one folder per start (0, then each resume)
    checkpoints/         latest.json + step_<N>/{model.zip, replay_buffer.pkl}
    best_model.zip       best mean evaluation return
    final_model.zip      at the end of training
    error.txt            traceback of a failed run
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_rap.files import read_json, write_json

RUNS = "runs"
INDEX = "index.csv"


class RunFolder:
    """The files of one run.

    :param path: the run's folder
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.config = self.path / "config.yaml"
        self.status = self.path / "status.json"
        self.evaluations = self.path / "evaluations.jsonl"
        self.checkpoints = self.path / "checkpoints"
        self.best_model = self.path / "best_model.zip"
        self.final_model = self.path / "final_model.zip"
        self.error = self.path / "error.txt"
        self.logs_dir = self.path / "logs"

    def logs(self, start_step: int) -> Path:
        """:param start_step: the agent step the (resumed) training starts from
        :return: the folder of SB3's log for that start"""
        return self.logs_dir / f"from_{start_step}"

    def read_status(self) -> dict[str, Any] | None:
        """:return: the status record, or None before the run started"""
        return read_json(self.status) if self.status.is_file() else None

    def write_status(self, status: dict[str, Any]) -> None:
        """:param status: the status record, written atomically"""
        write_json(self.status, status)


def run_folder(out: str | Path, method: str, task: str, seed: int) -> RunFolder:
    """:param out: the results folder
    :param method: run label (algorithm or sweep variant)
    :param task: env id
    :param seed: seed
    :return: the run's folder"""
    return RunFolder(Path(out) / RUNS / method / task / f"seed_{seed}")


def run_folders(out: str | Path) -> list[RunFolder]:
    """:param out: the results folder
    :return: every run folder that has a status, in name order"""
    return [RunFolder(p.parent) for p in sorted((Path(out) / RUNS).glob("*/*/seed_*/status.json"))]
