"""Gymnasium ids of the package's envs (docs/ARCHITECTURE.md, "Environment conventions")."""

from __future__ import annotations

import gymnasium as gym

from sb3_rap.envs.backgrounds import BACKGROUNDS
from sb3_rap.envs.dmc import PAPER_TASKS

ROBOSUITE_TASKS = ("Door", "TwoArmPegInHole")


def dmc_id(domain: str, task: str, background: str) -> str:
    """:return: the id of a paper DMC task with a background, e.g. ``DMC-cheetah-run-natural-v0``"""
    return f"DMC-{domain}-{task}-{background}-v0"


def robosuite_id(task: str, distracted: bool) -> str:
    """:return: e.g. ``Robosuite-Door-v0`` or ``Robosuite-Door-distracted-v0``"""
    return f"Robosuite-{task}-distracted-v0" if distracted else f"Robosuite-{task}-v0"


def pendulum_id(background: str, distractor: bool = False) -> str:
    """:return: e.g. ``PixelPendulum-natural-v0``, or ``PixelPendulum-natural-distractor-v0`` with one
    distractor pendulum"""
    return f"PixelPendulum-{background}{'-distractor' if distractor else ''}-v0"


def env_ids() -> list[str]:
    """:return: every id this package registers"""
    ids = [dmc_id(d, t, b) for d, t in PAPER_TASKS for b in BACKGROUNDS] + ["DMC-v0"]
    ids += [robosuite_id(t, d) for t in ROBOSUITE_TASKS for d in (False, True)]
    ids += [pendulum_id(b, d) for b in BACKGROUNDS for d in (False, True)]
    return ids + ["Highway-pixels-v0", "CARLA-Town04-v0"]


def _register(env_id: str, entry_point: str, nondeterministic: bool = False, **kwargs) -> None:
    # id_kwargs: the env refuses gym.make(env_id, background=...) that contradicts what the id names
    if env_id not in gym.registry:
        gym.register(
            id=env_id,
            entry_point=entry_point,
            nondeterministic=nondeterministic,
            kwargs={**kwargs, "id_kwargs": kwargs} if kwargs else {},
        )


def register_envs() -> None:
    """Register all ids (idempotent); ``DMC-v0`` takes any suite task via ``domain=`` and ``task=``."""
    for domain, task in PAPER_TASKS:
        for background in BACKGROUNDS:
            _register(
                dmc_id(domain, task, background),
                "sb3_rap.envs.dmc:DMCEnv",
                domain=domain,
                task=task,
                background=background,
            )
    _register("DMC-v0", "sb3_rap.envs.dmc:DMCEnv")
    for task in ROBOSUITE_TASKS:
        for distracted in (False, True):
            _register(
                robosuite_id(task, distracted),
                "sb3_rap.envs.robosuite:RobosuiteEnv",
                task=task,
                distracted=distracted,
            )
    for background in BACKGROUNDS:
        for distractor in (False, True):
            _register(
                pendulum_id(background, distractor),
                "sb3_rap.envs.pendulum:PixelPendulumEnv",
                background=background,
                distractors=int(distractor),
            )
    _register("Highway-pixels-v0", "sb3_rap.envs.highway:HighwayPixelsEnv")
    # A CARLA server is not deterministic under a seed (its physics and traffic run on their own).
    _register("CARLA-Town04-v0", "sb3_rap.envs.carla:CarlaEnv", nondeterministic=True, town="Town04")
