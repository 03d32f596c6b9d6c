"""The envs of one run: its task's training and evaluation splits."""

from __future__ import annotations

import gymnasium as gym
from stable_baselines3.common.monitor import Monitor

import sb3_rap.envs  # noqa: F401  (registers the env ids, also in a fresh worker process)
from sb3_rap.experiments.spec import RunSpec

# The evaluation env's seed is the run's seed plus this, so its episodes differ from training's.
EVAL_SEED_OFFSET = 10_000


def make_env(spec: RunSpec, split: str) -> gym.Env:
    """:param spec: the run
    :param split: ``"train"`` or ``"eval"``
    :return: the run's env of that split, in SB3's ``Monitor``"""
    return Monitor(gym.make(spec.task, split=split, **(spec.hyperparams.get("env_kwargs") or {})))
