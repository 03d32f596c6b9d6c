"""Checkpoints of model and replay buffer that a killed run resumes from.

Layout of a checkpoint folder::

    latest.json              {"agent_steps": N, "n_updates": U, "folder": "step_<N>"}
    step_<N>/model.zip       model (weights, optimisers, step counters)
    step_<N>/replay_buffer.pkl

A checkpoint is written whole into its own ``step_<N>`` folder, each file atomically; then
``latest.json`` is replaced atomically to point at it, and only then are older step folders removed.
A kill at any moment leaves ``latest.json`` pointing at a complete checkpoint.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import GymEnv

from sb3_rap.callbacks.schedule import StepSchedule
from sb3_rap.files import atomic_write, read_json, write_json

POINTER = "latest.json"


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint.

    :param agent_steps: the model's ``num_timesteps`` when it was written
    :param n_updates: gradient steps done by then
    :param model_path: the model's zip file
    :param buffer_path: the replay buffer's pickle
    """

    agent_steps: int
    n_updates: int
    model_path: Path
    buffer_path: Path


def save_checkpoint(model: OffPolicyAlgorithm, folder: str | Path) -> Checkpoint:
    """Write a checkpoint of ``model`` (with its replay buffer) and make it the latest.

    :param model: an off-policy model (it has a replay buffer)
    :param folder: the checkpoint folder
    :return: the checkpoint written
    """
    folder = Path(folder)
    step_dir = folder / f"step_{model.num_timesteps:09d}"
    checkpoint = Checkpoint(
        model.num_timesteps,
        int(getattr(model, "_n_updates", 0)),
        step_dir / "model.zip",
        step_dir / "replay_buffer.pkl",
    )
    atomic_write(checkpoint.model_path, model.save)
    atomic_write(checkpoint.buffer_path, model.save_replay_buffer)
    write_json(
        folder / POINTER,
        {"agent_steps": checkpoint.agent_steps, "n_updates": checkpoint.n_updates, "folder": step_dir.name},
    )
    for old in folder.glob("step_*"):
        if old.is_dir() and old != step_dir:
            shutil.rmtree(old)
    return checkpoint


def latest_checkpoint(folder: str | Path) -> Checkpoint | None:
    """:param folder: a checkpoint folder
    :return: its latest complete checkpoint, or None if there is none"""
    pointer = Path(folder) / POINTER
    if not pointer.is_file():
        return None
    info = read_json(pointer)
    step_dir = Path(folder) / info["folder"]
    return Checkpoint(
        int(info["agent_steps"]),
        int(info["n_updates"]),
        step_dir / "model.zip",
        step_dir / "replay_buffer.pkl",
    )


def load_checkpoint(
    algo: type[OffPolicyAlgorithm], checkpoint: Checkpoint, env: GymEnv | None, device: str = "auto"
) -> OffPolicyAlgorithm:
    """Rebuild a model from a checkpoint, replay buffer included, to continue with
    ``model.learn(total - model.num_timesteps, reset_num_timesteps=False)``.

    :param algo: the model's class
    :param checkpoint: from :func:`latest_checkpoint`
    :param env: the training env; None reads the model and its buffer without one (to inspect, not to train)
    :param device: torch device
    :return: the model, at ``checkpoint.agent_steps``
    """
    model = algo.load(checkpoint.model_path, env=env, device=device)
    model.load_replay_buffer(checkpoint.buffer_path)
    return model


class ResumableCheckpointCallback(BaseCallback):
    """Every ``save_freq`` agent steps, :func:`save_checkpoint` into ``folder``. The schedule follows
    the model's step counter, so a resumed run keeps it. Checkpoints are taken at the start of a rollout:
    the previous rollout's transitions are in the replay buffer and its gradient steps are done, which is
    where a resumed ``learn()`` starts again (a checkpoint at a rollout's end would lose its gradient steps).

    :param save_freq: agent steps between checkpoints
    :param folder: the checkpoint folder
    :param verbose: 1 prints each checkpoint
    """

    model: OffPolicyAlgorithm  # the checkpoints hold its replay buffer

    def __init__(self, save_freq: int, folder: str | Path, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.schedule = StepSchedule(save_freq, "save_freq")
        self.folder = Path(folder)

    def _on_training_start(self) -> None:
        self.schedule.start(self.num_timesteps)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self.schedule.due(self.num_timesteps):
            checkpoint = save_checkpoint(self.model, self.folder)
            if self.verbose:
                print(f"checkpoint at {checkpoint.agent_steps} steps: {checkpoint.model_path.parent}")
