"""A run's status record (``status.json`` and the index rows): running, done or failed."""

from __future__ import annotations

from typing import Any

from sb3_rap.experiments.layout import RunFolder
from sb3_rap.experiments.spec import RunSpec


def spec_record(spec: RunSpec) -> dict[str, Any]:
    """:return: the identity of a run, as status and index rows carry it"""
    return {
        "run_id": spec.run_id,
        "method": spec.method,
        "algo": spec.algo,
        "task": spec.task,
        "seed": spec.seed,
        "n_timesteps": int(spec.hyperparams["n_timesteps"]),
    }


def initial_status(spec: RunSpec) -> dict[str, Any]:
    """:return: the status record of a run that has just started"""
    return {
        **spec_record(spec),
        "status": "running",
        "agent_steps": 0,
        "final_mean": None,
        "seconds": None,
        "resumed_from": None,
        "error": None,
    }


def record_failure(
    folder: RunFolder, status: dict[str, Any], exc: BaseException, text: str
) -> dict[str, Any]:
    """Mark a run failed: traceback into ``error.txt``, the error in its status.

    :param folder: the run's folder
    :param status: the status record so far
    :param exc: the exception
    :param text: the traceback text
    :return: the updated status record (also written)
    """
    folder.path.mkdir(parents=True, exist_ok=True)
    folder.error.write_text(text)
    status = {**status, "status": "failed", "error": f"{type(exc).__name__}: {exc}".strip()}
    folder.write_status(status)
    return status
