"""Save a grid of observations from every env and mode (train and eval splits for distracted ones).

One row per env / mode / split, one column per episode (the newest frame after a few random steps).

    python examples/show_envs.py results/envs_grid.png [--episodes 4] [--fast-render] [--only PixelPendulum]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np

import sb3_rap.envs  # noqa: F401  (registers the ids)
from sb3_rap.envs.carla import CarlaUnavailableError
from sb3_rap.envs.dmc import PAPER_TASKS
from sb3_rap.envs.registration import ROBOSUITE_TASKS, dmc_id, pendulum_id, robosuite_id

TILE = 112  # tile height in pixels
LABEL_WIDTH = 300


def rows_to_show(fast_render: bool):
    """``(label, env id, kwargs)`` for every row of the grid."""
    dmc = {"fast_render": fast_render}
    for domain, task in PAPER_TASKS:
        yield f"{domain}-{task} none", dmc_id(domain, task, "none"), dmc
        for background in ("natural", "noise", "color"):
            for split in ("train", "eval"):
                yield (
                    f"{domain}-{task} {background} {split}",
                    dmc_id(domain, task, background),
                    {**dmc, "split": split},
                )
    for task in ROBOSUITE_TASKS:
        yield f"{task}", robosuite_id(task, False), {}
        for split in ("train", "eval"):
            yield f"{task} distracted {split}", robosuite_id(task, True), {"split": split}
    for distractor in (False, True):
        for split in ("train", "eval"):
            name = "pendulum distractor" if distractor else "pendulum"
            yield f"{name} natural {split}", pendulum_id("natural", distractor), {"split": split}
    yield "highway", "Highway-pixels-v0", {}
    for split in ("train", "eval"):
        yield f"CARLA Town04 {split}", "CARLA-Town04-v0", {"split": split}


def episode_frames(env: gym.Env, episodes: int, steps: int) -> list[np.ndarray]:
    """The newest frame after ``steps`` gentle random actions (or the episode's end), for each episode."""
    frames = []
    env.action_space.seed(0)
    for episode in range(episodes):
        obs, _ = env.reset(seed=episode)
        for _ in range(steps):
            # Scaled down: full random steering drives the highway car off the road within a second.
            obs, _, terminated, truncated, _ = env.step(0.3 * env.action_space.sample())
            if terminated or truncated:
                break
        frames.append(obs[-3:].transpose(1, 2, 0))
    return frames


def grid_row(label: str, frames: list[np.ndarray]) -> np.ndarray:
    """A labelled row of tiles (BGR, for OpenCV)."""
    tiles = [
        cv2.resize(f, (round(TILE * f.shape[1] / f.shape[0]), TILE), interpolation=cv2.INTER_NEAREST)
        for f in frames
    ]
    row = np.hstack([np.pad(t, ((2, 2), (2, 2), (0, 0)), constant_values=255) for t in tiles])
    text = np.full((row.shape[0], LABEL_WIDTH, 3), 255, np.uint8)
    cv2.putText(
        text, label, (6, row.shape[0] // 2 + 6), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA
    )
    return np.hstack([text, row[..., ::-1]])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("output", nargs="?", default="results/envs_grid.png", help="PNG to write")
    parser.add_argument("--episodes", type=int, default=4, help="columns: one episode each")
    parser.add_argument("--steps", type=int, default=5, help="random steps before the frame is taken")
    parser.add_argument("--fast-render", action="store_true", help="DMC without shadows (faster)")
    parser.add_argument("--only", default="", help="the rows whose env id contains this text")
    args = parser.parse_args()
    rows = []
    for label, env_id, kwargs in rows_to_show(args.fast_render):
        if args.only not in env_id:
            continue
        try:
            env = gym.make(env_id, **kwargs)
        except CarlaUnavailableError as exc:
            print(f"skipping {label}: {exc}")
            continue
        rows.append(grid_row(label, episode_frames(env, args.episodes, args.steps)))
        env.close()
        print(f"{label}: done")
    width = max(r.shape[1] for r in rows)
    grid = np.vstack(
        [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0)), constant_values=255) for r in rows]
    )
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(args.output, grid)
    print(f"wrote {args.output} ({len(rows)} rows)")


if __name__ == "__main__":
    main()
