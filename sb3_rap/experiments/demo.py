"""The demo: RAPSAC on a distracted DMC task for a short budget, evaluated on the held-out footage."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import sb3_rap.envs  # noqa: F401  (registers the ids)
from sb3_rap.algos import RAPSAC

DEMO_ENV = "DMC-cartpole-swingup-natural-v0"


def run_demo(
    *,
    env_id: str = DEMO_ENV,
    timesteps: int = 1000,
    learning_starts: int = 250,
    image_size: int = 84,
    eval_episodes: int = 3,
    seed: int = 0,
    bf16: bool = True,
    out: str | Path = "results/demo",
) -> dict[str, Any]:
    """Train, evaluate on ``split="eval"``, print the result and save ``rapsac.zip`` and ``result.json``.

    :param env_id: registered env id
    :param timesteps: agent steps (x action repeat = env frames)
    :param learning_starts: agent steps collected before the first update
    :param image_size: rendered frames are N x N pixels
    :param eval_episodes: evaluation episodes on the held-out footage
    :param seed: seed of the model and the envs
    :param bf16: bf16 autocast for the updates (False: the fp32 reference)
    :param out: folder for ``rapsac.zip`` and ``result.json``
    :return: the result (also in ``out/result.json``)
    """
    out = Path(out)
    env_kwargs = dict(image_size=image_size)
    env = Monitor(gym.make(env_id, **env_kwargs))
    model = RAPSAC(
        "CnnPolicy", env, buffer_size=max(timesteps, 1000), learning_starts=learning_starts,
        mixed_precision=bf16, seed=seed, verbose=0, device="auto",
    )
    print(f"training RAPSAC on {env_id} ({image_size}x{image_size}, action repeat "
          f"{env.get_wrapper_attr('action_repeat')}) for {timesteps} agent steps on {model.device}"
          f"{' with bf16 autocast' if bf16 else ''}")
    start = time.perf_counter()
    model.learn(timesteps, progress_bar=True)
    train_seconds = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "rapsac")

    eval_env = Monitor(gym.make(env_id, split="eval", **env_kwargs))
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=eval_episodes, deterministic=True)
    result = {
        "algo": "RAPSAC",
        "env": env_id,
        "agent_steps": model.num_timesteps,
        "env_frames": model.num_timesteps * env.get_wrapper_attr("action_repeat"),
        "gradient_steps": model._n_updates,
        "eval_split": "eval",
        "eval_episodes": eval_episodes,
        "eval_return_mean": float(mean),
        "eval_return_std": float(std),
        "train_seconds": round(train_seconds, 1),
        "torch": torch.__version__,
    }
    (out / "result.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    print(f"saved {out / 'rapsac.zip'} and {out / 'result.json'}")
    return result
