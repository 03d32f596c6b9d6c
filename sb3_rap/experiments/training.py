"""One run: train with evaluation, diagnostics and checkpoints into its folder; resume a killed one."""

from __future__ import annotations

import shutil
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import configure
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from sb3_rap.callbacks import DistractionEvalCallback, MetricDiagnosticsCallback, ResumableCheckpointCallback
from sb3_rap.callbacks.checkpoint import latest_checkpoint, load_checkpoint
from sb3_rap.experiments.layout import RunFolder, run_folder
from sb3_rap.experiments.methods import method_class
from sb3_rap.experiments.progress import RunProgressCallback
from sb3_rap.experiments.results import write_index
from sb3_rap.experiments.run_config import write_config
from sb3_rap.experiments.run_env import EVAL_SEED_OFFSET, make_env
from sb3_rap.experiments.spec import RunOptions, RunSpec
from sb3_rap.experiments.status import initial_status, record_failure
from sb3_rap.files import atomic_write, read_jsonl, write_jsonl

# Section keys that are not the algorithm's keyword arguments.
NOT_ALGO_KWARGS = ("n_timesteps", "policy", "env_kwargs")

ExtraCallbacks = Callable[[RunSpec], list[BaseCallback]]


def train_run(
    spec: RunSpec,
    options: RunOptions,
    out: str | Path,
    resume: bool = False,
    extra_callbacks: ExtraCallbacks | None = None,
) -> dict[str, Any]:
    """Train one run into ``out/runs/<method>/<task>/seed_<seed>``. It never raises for a failing run:
    the traceback goes to ``error.txt`` and the status says ``failed``.

    With ``resume``, a run already ``done`` is left as it is, and one with a checkpoint continues from
    it: model, replay buffer and step counter from the checkpoint, evaluations after it dropped (they
    are repeated), ``learn(..., reset_num_timesteps=False)`` up to the same total. Anything else starts
    afresh. While it trains, its ``status.json`` and ``out/index.csv`` are kept current
    (:class:`~sb3_rap.experiments.progress.RunProgressCallback`).

    :param spec: the run
    :param options: what the runs share
    :param out: the results folder
    :param resume: continue from the latest checkpoint
    :param extra_callbacks: more callbacks for the run (picklable for the process-pool and Ray backends)
    :return: the status record: the run's identity, ``status``, ``agent_steps``, ``final_mean``, ``seconds``,
        ``resumed_from`` and ``error``
    """
    folder = run_folder(out, spec.method, spec.task, spec.seed)
    previous = folder.read_status()
    if resume and previous is not None and previous["status"] == "done":
        return previous
    start = time.perf_counter()
    status = initial_status(spec)
    envs: list[gym.Env] = []
    try:
        if options.threads:
            torch.set_num_threads(options.threads)
        checkpoint = latest_checkpoint(folder.checkpoints) if resume else None
        folder.path.mkdir(parents=True, exist_ok=True)
        if checkpoint is None:  # a fresh start leaves nothing of an earlier attempt to resume from
            for stale in (folder.evaluations, folder.error, folder.best_model, folder.final_model):
                stale.unlink(missing_ok=True)
            for stale in (folder.checkpoints, folder.logs_dir):
                shutil.rmtree(stale, ignore_errors=True)
        else:
            status["resumed_from"] = status["agent_steps"] = checkpoint.agent_steps
            kept = [
                row for row in read_jsonl(folder.evaluations) if row["agent_steps"] <= checkpoint.agent_steps
            ]
            write_jsonl(folder.evaluations, kept)
        write_config(folder, spec, options)
        folder.write_status(status)
        write_index(out)

        env, eval_env = make_env(spec, "train"), make_env(spec, "eval")
        envs += [env, eval_env]
        eval_env.reset(seed=spec.seed + EVAL_SEED_OFFSET)
        algo = method_class(spec.algo)
        if checkpoint is None:
            kwargs = {k: v for k, v in spec.hyperparams.items() if k not in NOT_ALGO_KWARGS}
            model = algo(
                spec.hyperparams.get("policy", "CnnPolicy"),
                env,
                seed=spec.seed,
                device=options.device,
                verbose=options.verbose,
                **kwargs,
            )
        else:
            assert issubclass(algo, OffPolicyAlgorithm)  # a checkpoint holds its writer's replay buffer
            model = load_checkpoint(algo, checkpoint, env, options.device)
        model.set_logger(
            configure(
                str(folder.logs(model.num_timesteps)), ["csv"] + (["stdout"] if options.verbose else [])
            )
        )

        callbacks = _callbacks(model, spec, options, folder, eval_env)
        callbacks.append(RunProgressCallback(folder, out, options.status_interval))
        callbacks += extra_callbacks(spec) if extra_callbacks is not None else []
        total = int(spec.hyperparams["n_timesteps"])
        model.learn(
            total - model.num_timesteps,
            callback=CallbackList(callbacks),
            reset_num_timesteps=checkpoint is None,
            progress_bar=options.progress_bar,
        )
        atomic_write(folder.final_model, model.save)
        evaluations = read_jsonl(folder.evaluations)
        status.update(
            status="done",
            agent_steps=int(model.num_timesteps),
            final_mean=evaluations[-1]["mean"] if evaluations else None,
        )
    except Exception as exc:  # noqa: BLE001 - a failed run is recorded in its status, the grid goes on
        status = record_failure(folder, status, exc, traceback.format_exc())
    finally:
        for env in envs:
            env.close()
    status["seconds"] = round(time.perf_counter() - start, 1)
    folder.write_status(status)
    write_index(out)
    return status


def _callbacks(
    model, spec: RunSpec, options: RunOptions, folder: RunFolder, eval_env: gym.Env
) -> list[BaseCallback]:
    callbacks: list[BaseCallback] = [
        DistractionEvalCallback(
            eval_env,
            options.eval_freq,
            options.eval_episodes,
            folder.evaluations,
            folder.best_model,
            verbose=options.verbose,
        )
    ]
    checkpoint_freq = options.eval_freq if options.checkpoint_freq is None else options.checkpoint_freq
    if checkpoint_freq:
        callbacks.append(
            ResumableCheckpointCallback(checkpoint_freq, folder.checkpoints, verbose=options.verbose)
        )
    diagnostics_freq = options.eval_freq if options.diagnostics_freq is None else options.diagnostics_freq
    if diagnostics_freq:
        callbacks.append(MetricDiagnosticsCallback(diagnostics_freq))
    return callbacks
