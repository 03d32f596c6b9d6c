"""Run a grid of :class:`RunSpec` on one machine (one after another, or a process pool) or on a Ray
cluster. A failing run is recorded in its folder and the index; the others go on."""

from __future__ import annotations

import multiprocessing
import traceback
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from sb3_rap.experiments.layout import run_folder
from sb3_rap.experiments.results import write_index
from sb3_rap.experiments.run_config import resume_conflict
from sb3_rap.experiments.spec import RunOptions, RunSpec
from sb3_rap.experiments.status import initial_status, record_failure
from sb3_rap.experiments.training import ExtraCallbacks, train_run

BACKENDS = ("local", "ray")


def run_grid(
    specs: Sequence[RunSpec],
    options: RunOptions,
    out: str | Path,
    *,
    backend: str = "local",
    workers: int = 1,
    ray_address: str | None = None,
    cpus_per_run: float = 1.0,
    resume: bool = False,
    extra_callbacks: ExtraCallbacks | None = None,
) -> list[dict[str, Any]]:
    """Run every spec into ``out`` and write ``out/index.csv``.

    :param specs: the runs (see :func:`~sb3_rap.experiments.spec.expand_grid`)
    :param options: what the runs share
    :param out: the results folder (on a cluster: a folder every node sees)
    :param backend: ``"local"`` (``workers`` 1: one run after another in this process, each with its own
        progress bar when ``options.progress_bar``; more: a pool of that many processes) or ``"ray"``
    :param workers: processes of the local backend
    :param ray_address: the Ray cluster to join (``ray.init(address=...)``, e.g. ``"auto"``); None starts a
        local one unless Ray is already initialised in this process
    :param cpus_per_run: CPUs Ray reserves for each run
    :param resume: skip runs already done and continue the others from their latest checkpoint (with
        the hyperparameters and ``RESULT_OPTIONS`` they were started with: a difference is a ValueError)
    :param extra_callbacks: more callbacks for each run (must be picklable for a pool or Ray)
    :return: the status records, in the order of ``specs``
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    out = Path(out).resolve()
    conflicts = [c for spec in specs if (c := resume_conflict(spec, options, out))] if resume else []
    if conflicts:
        raise ValueError(f"runs to resume were started otherwise: {'; '.join(conflicts)}")
    out.mkdir(parents=True, exist_ok=True)
    run_kwargs: dict[str, Any] = dict(out=out, resume=resume, extra_callbacks=extra_callbacks)  # train_run's
    if backend == "ray":
        results = _run_ray(specs, options, run_kwargs, ray_address, cpus_per_run)
    elif workers == 1:
        results = (train_run(spec, options, **run_kwargs) for spec in specs)
    else:
        results = _run_pool(specs, options, run_kwargs, workers)
    by_id = {}
    for status in _report(results, len(specs), options.progress_bar and (backend == "ray" or workers > 1)):
        by_id[status["run_id"]] = status
    write_index(out)
    return [by_id[spec.run_id] for spec in specs]


def _report(results: Iterable[dict[str, Any]], total: int, bar: bool) -> Iterator[dict[str, Any]]:
    """Print one line per finished run (a progress bar over the runs when ``bar``)."""
    with tqdm(total=total, desc="runs", unit="run", disable=not bar) as progress:
        for status in results:
            message = f"{status['status']:>6}  {status['run_id']}  steps {status['agent_steps']}"
            if status["final_mean"] is not None:
                message += f"  final return {status['final_mean']:.2f}"
            if status["error"]:
                message += f"  ({status['error']})"
            progress.write(message)
            progress.update()
            yield status


def _crashed(spec: RunSpec, out: Path, exc: BaseException) -> dict[str, Any]:
    """The status of a run whose worker died (the run could not record its own failure)."""
    text = "".join(traceback.format_exception(exc))
    folder = run_folder(out, spec.method, spec.task, spec.seed)
    return record_failure(folder, folder.read_status() or initial_status(spec), exc, text)


def _run_pool(
    specs: Sequence[RunSpec], options: RunOptions, run_kwargs: dict[str, Any], workers: int
) -> Iterator[dict[str, Any]]:
    # spawn: a fresh interpreter per worker (MuJoCo's GL contexts and torch threads do not survive fork)
    options = replace(options, progress_bar=False)
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(train_run, spec, options, **run_kwargs): spec for spec in specs}
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # noqa: BLE001 - the worker process died (killed, out of memory)
                yield _crashed(futures[future], run_kwargs["out"], exc)


def _run_ray(
    specs: Sequence[RunSpec],
    options: RunOptions,
    run_kwargs: dict[str, Any],
    address: str | None,
    cpus_per_run: float,
) -> Iterator[dict[str, Any]]:
    import ray

    started = not ray.is_initialized()
    if started:
        ray.init(address=address)
    try:
        remote = ray.remote(num_cpus=cpus_per_run, max_retries=0)(train_run)
        options = replace(options, progress_bar=False)
        pending = {remote.remote(spec, options, **run_kwargs): spec for spec in specs}
        while pending:
            (ready,), _ = ray.wait(list(pending), num_returns=1)
            spec = pending.pop(ready)
            try:
                yield ray.get(ready)
            except ray.exceptions.RayError as exc:  # the worker died or the node was lost
                yield _crashed(spec, run_kwargs["out"], exc)
    finally:
        if started:
            ray.shutdown()
