"""Evaluation on the held-out distraction split, counted in environment frames (the paper's x-axis)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sb3_rap.callbacks.schedule import StepSchedule
from sb3_rap.files import append_jsonl, atomic_write, read_jsonl


def env_attr(env: gym.Env | VecEnv, name: str, default: Any) -> Any:
    """:param env: an env (through its wrappers) or the first env of a VecEnv
    :param name: attribute name, e.g. ``"action_repeat"``
    :param default: returned when the env has no such attribute
    :return: the attribute"""
    try:
        return env.get_attr(name)[0] if isinstance(env, VecEnv) else env.get_wrapper_attr(name)
    except AttributeError:
        return default


class DistractionEvalCallback(BaseCallback):
    """Every ``eval_freq`` agent steps, and once more when training ends, run ``n_eval_episodes``
    episodes on the evaluation env; log ``eval/mean_reward``, ``eval/std_reward``,
    ``eval/mean_ep_length`` and ``eval/env_frames``; append a line to ``results_path``; keep the model
    with the best mean return.

    Environment frames are agent steps x the training env's ``action_repeat`` (1 for an env without
    one). The schedule follows the model's step counter, so a run resumed from a checkpoint
    (``reset_num_timesteps=False``) evaluates at the same steps as one that never stopped; rows already
    in ``results_path`` are kept and count for the best model.

    :param eval_env: the evaluation env, made with ``split="eval"`` (an env whose ``split`` is another
        one is refused); wrap it in SB3's ``Monitor`` so that returns are the env's own
    :param eval_freq: agent steps between evaluations
    :param n_eval_episodes: episodes per evaluation
    :param results_path: JSON-lines file, one line per evaluation: ``agent_steps``, ``env_frames``,
        ``mean``, ``std`` and the per-episode ``returns`` and ``lengths`` (None: not written)
    :param best_model_path: zip file of the model with the best mean return (None: not kept)
    :param deterministic: act with the policy's mean action
    :param verbose: 1 prints each evaluation
    """

    def __init__(
        self,
        eval_env: gym.Env | VecEnv,
        eval_freq: int,
        n_eval_episodes: int = 10,
        results_path: str | Path | None = None,
        best_model_path: str | Path | None = None,
        deterministic: bool = True,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if n_eval_episodes < 1:
            raise ValueError(f"n_eval_episodes must be >= 1, got {n_eval_episodes}")
        self.schedule = StepSchedule(eval_freq, "eval_freq")
        split = env_attr(eval_env, "split", "eval")
        if split != "eval":
            raise ValueError(
                f"the evaluation env uses split={split!r}: evaluate on the held-out distraction footage / "
                f"randomisation stream, gym.make(env_id, split='eval', ...)"
            )
        self.eval_env = eval_env if isinstance(eval_env, VecEnv) else DummyVecEnv([lambda: eval_env])
        self.n_eval_episodes, self.deterministic = n_eval_episodes, deterministic
        self.results_path = None if results_path is None else Path(results_path)
        self.best_model_path = None if best_model_path is None else Path(best_model_path)
        self.evaluations: list[dict[str, Any]] = []
        self.best_mean = -np.inf
        self.frames_per_step = 1
        self._last_eval = -1

    def _init_callback(self) -> None:
        self.frames_per_step = int(env_attr(self.training_env, "action_repeat", 1))
        if self.results_path is not None:
            self.evaluations = read_jsonl(self.results_path)
        self.best_mean = max((row["mean"] for row in self.evaluations), default=-np.inf)

    def _on_training_start(self) -> None:
        self.schedule.start(self.num_timesteps)

    def _on_step(self) -> bool:
        if self.schedule.due(self.num_timesteps):
            self.evaluate()
        return True

    def _on_training_end(self) -> None:
        if self._last_eval != self.num_timesteps:
            self.evaluate()

    def evaluate(self) -> dict[str, Any]:
        """Evaluate now, log, write the results line and keep the model if it is the best.

        :return: the results line
        """
        returns, lengths = evaluate_policy(
            self.model,
            self.eval_env,
            n_eval_episodes=self.n_eval_episodes,
            deterministic=self.deterministic,
            return_episode_rewards=True,
        )
        assert isinstance(returns, list) and isinstance(lengths, list)  # return_episode_rewards=True
        row: dict[str, Any] = {
            "agent_steps": int(self.num_timesteps),
            "env_frames": int(self.num_timesteps * self.frames_per_step),
            "mean": float(np.mean(returns)),
            "std": float(np.std(returns)),
            "returns": [float(r) for r in returns],
            "lengths": [int(n) for n in lengths],
        }
        self._last_eval = self.num_timesteps
        self.evaluations.append(row)
        if self.results_path is not None:
            append_jsonl(self.results_path, row)
        if row["mean"] > self.best_mean:
            self.best_mean = row["mean"]
            if self.best_model_path is not None:
                atomic_write(self.best_model_path, self.model.save)
        for key, value in (
            ("mean_reward", row["mean"]),
            ("std_reward", row["std"]),
            ("mean_ep_length", float(np.mean(lengths))),
            ("env_frames", row["env_frames"]),
            ("best_mean_reward", self.best_mean),
        ):
            self.logger.record(f"eval/{key}", value)
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        if self.verbose:
            print(
                f"eval at {row['agent_steps']} steps ({row['env_frames']} frames): "
                f"{row['mean']:.2f} +- {row['std']:.2f} over {len(returns)} episodes"
            )
        return row
