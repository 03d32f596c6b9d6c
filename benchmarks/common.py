"""Shared pieces of the update benchmarks: a pixel task's spaces, one buffer stream, interleaved timing."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.logger import Logger


class ImageSpaces(gym.Env):
    """Only the spaces of a pixel task (9xSxS images, 6-D actions as cheetah-run): the
    benchmarks never step it, the buffer is filled directly."""

    def __init__(self, image_size: int = 84, action_dim: int = 6) -> None:
        self.observation_space = gym.spaces.Box(0, 255, (9, image_size, image_size), np.uint8)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (action_dim,), np.float32)

    def reset(self, *, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


def make_transitions(n: int, image_size: int, action_dim: int, seed: int = 0) -> dict[str, np.ndarray]:
    """A stream of ``n + 3`` random RGB frames with actions and rewards."""
    rng = np.random.default_rng(seed)
    return dict(
        frames=rng.integers(0, 256, (n + 3, 3, image_size, image_size), dtype=np.uint8),
        actions=rng.uniform(-1, 1, (n, action_dim)).astype(np.float32),
        rewards=rng.uniform(0, 1, n).astype(np.float32),
    )


def fill(model, transitions: dict[str, np.ndarray]):
    """Add the stream to ``model``'s buffer as stacks of 3 frames (next_obs = obs shifted by one)."""
    model.set_logger(Logger(folder=None, output_formats=[]))
    frames = transitions["frames"]
    size = frames.shape[-1]
    for t in range(len(transitions["rewards"])):
        obs = frames[t : t + 3].reshape(1, 9, size, size)
        next_obs = frames[t + 1 : t + 4].reshape(1, 9, size, size)
        action, reward = transitions["actions"][t : t + 1], transitions["rewards"][t : t + 1]
        model.replay_buffer.add(obs, next_obs, action, reward, np.zeros(1), [{}])
    return model


def check_device(device: str) -> str:
    """``device``, or an error where it names CUDA on a machine without one (SB3 would fall back to the
    CPU silently, and the figures would be labelled with the wrong device)."""
    if torch.device(device).type == "cuda" and not torch.cuda.is_available():
        raise SystemExit(
            f"--device {device}: torch sees no CUDA device here; run on a GPU machine or use --device cpu"
        )
    return device


def synchronize() -> None:
    """Wait for queued CUDA work, so that a timer read after it counts that work (a no-op on CPU)."""
    if torch.cuda.is_initialized():
        torch.cuda.synchronize()


def time_rounds(
    runs: dict[str, Callable[[], None]], steps: int, rounds: int
) -> dict[str, tuple[float, float]]:
    """Time each ``run`` (which does ``steps`` gradient steps) in turn, round after round, each round
    starting one further on; :return: median (wall-clock, process CPU-time) steps per second."""
    names = list(runs)
    wall: dict[str, list[float]] = {name: [] for name in names}
    cpu: dict[str, list[float]] = {name: [] for name in names}
    for r in range(rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            start, cpu_start = time.perf_counter(), time.process_time()
            runs[name]()
            synchronize()
            wall[name].append(steps / (time.perf_counter() - start))
            cpu[name].append(steps / (time.process_time() - cpu_start))
    return {name: (statistics.median(wall[name]), statistics.median(cpu[name])) for name in names}


def ratio_table(rates: dict[str, tuple[float, float]], base: str) -> str:
    """Markdown table of steps/s and ratios to ``base``, wall-clock and CPU time."""
    bw, bc = rates[base]
    lines = [
        f"| variant | steps/s (wall) | ratio to {base} (wall) | steps/s (CPU time) | ratio (CPU time) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, (w, c) in rates.items():
        lines.append(f"| {name} | {w:.2f} | {w / bw:.2f} | {c:.2f} | {c / bc:.2f} |")
    return "\n".join(lines)
