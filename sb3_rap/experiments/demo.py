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
    bf16: bool | str = "auto",
    out: str | Path = "results/demo",
) -> dict[str, Any]:
    """Train, evaluate on ``split="eval"``, print the result and save ``rapsac.zip`` and ``result.json``.

    :param env_id: registered env id
    :param timesteps: agent steps (x action repeat = env frames)
    :param learning_starts: agent steps collected before the first update
    :param image_size: rendered frames are N x N pixels
    :param eval_episodes: evaluation episodes on the held-out footage
    :param seed: seed of the model and the envs
    :param bf16: bf16 autocast for the updates: True, False (the fp32 reference) or "auto" (bf16 where
        the CPU or GPU computes it natively, sb3_rap.nn.precision)
    :param out: folder for ``rapsac.zip`` and ``result.json``
    :return: the result (also in ``out/result.json``)
    """
    out = Path(out)
    env_kwargs: dict[str, Any] = dict(image_size=image_size)
    env = Monitor(gym.make(env_id, **env_kwargs))
    model = RAPSAC(
        "CnnPolicy",
        env,
        buffer_size=max(timesteps, 1000),
        learning_starts=learning_starts,
        mixed_precision=bf16,
        seed=seed,
        verbose=0,
        device="auto",
    )
    print(
        f"training RAPSAC on {env_id} ({image_size}x{image_size}, action repeat "
        f"{env.get_wrapper_attr('action_repeat')}) for {timesteps} agent steps on {model.device}"
        f" with {'bf16 autocast' if model.bf16_autocast else 'fp32'}"
    )
    start = time.perf_counter()
    model.learn(timesteps, progress_bar=True)
    train_seconds = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "rapsac")

    eval_env = Monitor(gym.make(env_id, split="eval", render_mode="rgb_array", **env_kwargs))
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=eval_episodes, deterministic=True)
    assert not isinstance(mean, list) and not isinstance(std, list)  # not return_episode_rewards: floats
    random_mean = random_policy_return(eval_env, eval_episodes, seed)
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
        "random_policy_return_mean": random_mean,
        "bf16_autocast": model.bf16_autocast,
        "train_seconds": round(train_seconds, 1),
        "torch": torch.__version__,
    }
    (out / "result.json").write_text(json.dumps(result, indent=2))
    plot_training(env, mean, random_mean, out / "curve.png")
    save_clip(model, eval_env, seed, out / "episode.gif")
    print(json.dumps(result, indent=2))
    print(
        f"held-out footage, {eval_episodes} episodes: RAPSAC {mean:.1f} +- {std:.1f}, "
        f"random policy {random_mean:.1f}"
    )
    for name in ("rapsac.zip", "result.json", "curve.png", "episode.gif"):
        print(f"saved {out / name}")
    return result


def random_policy_return(env: gym.Env, episodes: int, seed: int) -> float:
    """Mean return of uniformly random actions on ``env``, the reference the demo's return is read against."""
    env.action_space.seed(seed)
    returns = []
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        done, total = False, 0.0
        while not done:
            _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    return float(sum(returns) / len(returns))


def plot_training(env: Monitor, eval_mean: float, random_mean: float, path: Path) -> None:
    """Training episodes' returns against agent steps, beside the held-out evaluation and random policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    steps = np.cumsum(env.get_episode_lengths())
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, env.get_episode_rewards(), "o-", label="training episodes (train footage)")
    ax.axhline(eval_mean, color="C1", label="RAPSAC, held-out footage")
    ax.axhline(random_mean, color="grey", ls=":", label="random policy, held-out footage")
    ax.set(xlabel="agent steps", ylabel="episode return", title="sb3-rap demo: RAPSAC")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def save_clip(model: RAPSAC, env: gym.Env, seed: int, path: Path, max_frames: int = 100) -> None:
    """A GIF of the first ``max_frames`` agent steps of one deterministic episode, distractions included."""
    import numpy as np
    from PIL import Image

    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    for _ in range(max_frames - 1):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        frames.append(env.render())
        if terminated or truncated:
            break
    images = []
    for frame in frames:
        assert isinstance(frame, np.ndarray)  # an rgb_array env
        images.append(Image.fromarray(frame))
    fps = env.metadata.get("render_fps", 10)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
