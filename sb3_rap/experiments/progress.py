"""A running run's ``status.json`` and its grid's ``index.csv``, kept current while it trains."""

from __future__ import annotations

import time
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback

from sb3_rap.experiments.layout import RunFolder
from sb3_rap.experiments.results import write_index


class RunProgressCallback(BaseCallback):
    """At the end of a rollout, at most every ``interval`` seconds: the run's ``agent_steps`` into its
    ``status.json`` and the grid's ``index.csv`` rewritten (both atomically), so that progress can be
    followed and ``sb3-rap report`` run on what is done while the grid goes on.

    :param folder: the run's folder (its status has been written)
    :param out: the results folder
    :param interval: seconds between updates (0: every rollout)
    """

    def __init__(self, folder: RunFolder, out: str | Path, interval: float) -> None:
        super().__init__()
        self.folder, self.out, self.interval = folder, Path(out), float(interval)
        self._last = time.monotonic()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        if time.monotonic() - self._last < self.interval:
            return
        status = self.folder.read_status()
        assert status is not None  # train_run writes it before training starts
        self.folder.write_status({**status, "agent_steps": int(self.num_timesteps)})
        write_index(self.out)
        self._last = time.monotonic()
