"""Gradient steps per second of RAP and its peers, side by side, as ratios to PixelSAC.

Every algorithm gets the same pre-filled replay buffer contents (a stream of random 3x84x84 uint8
frames stacked by 3 into 9x84x84 observations; MetricSAC's default buffer for them),
the paper's encoder and networks (MetricSAC defaults: Table 2), batch 128, and is timed on
``model.train(gradient_steps=steps, batch_size=128)`` after ``warmup`` untimed steps. With
``--rounds`` > 1 the algorithms are timed in turn, round after round (each round starting with
the next algorithm), and the median is kept. Rates are given in wall-clock time and in this
process's CPU time (user + system), the steadier figure on a machine shared with other jobs.

    python benchmarks/bench_algos.py                 # 5 warm-up + 10 timed steps each
    python benchmarks/bench_algos.py --steps 5 --rounds 5 --threads 1
"""
from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.logger import Logger

from sb3_rap import DBCSAC, RAPSAC, DrQSAC, MICoSAC, PixelSAC

ALGOS = [PixelSAC, RAPSAC, MICoSAC, DBCSAC, DrQSAC]


class ImageSpaces(gym.Env):
    """Only the spaces of a pixel task (9x84x84 images, 6-D actions as cheetah-run): the
    benchmark never steps it, the buffer is filled directly."""

    def __init__(self, image_size: int, action_dim: int) -> None:
        self.observation_space = gym.spaces.Box(0, 255, (9, image_size, image_size), np.uint8)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (action_dim,), np.float32)

    def reset(self, *, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


def build(algo: type, args: argparse.Namespace, transitions: dict[str, np.ndarray]):
    env = ImageSpaces(args.image_size, args.action_dim)
    model = algo("CnnPolicy", env, buffer_size=args.buffer, seed=0, device="cpu", mixed_precision=args.bf16)
    model.set_logger(Logger(folder=None, output_formats=[]))
    frames, size = transitions["frames"], args.image_size
    for t in range(args.buffer):  # one stream of stacks of 3 frames: next_obs is obs shifted by one frame
        obs = frames[t : t + 3].reshape(1, 9, size, size)
        next_obs = frames[t + 1 : t + 4].reshape(1, 9, size, size)
        action, reward = transitions["actions"][t : t + 1], transitions["rewards"][t : t + 1]
        model.replay_buffer.add(obs, next_obs, action, reward, np.zeros(1), [{}])
    return model


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--warmup", type=int, default=5, help="untimed gradient steps per algorithm")
    parser.add_argument("--steps", type=int, default=10, help="timed gradient steps per algorithm and round")
    parser.add_argument("--rounds", type=int, default=1, help="timing rounds (median kept)")
    parser.add_argument("--batch-size", type=int, default=128)
    parser.add_argument("--image-size", type=int, default=84)
    parser.add_argument("--action-dim", type=int, default=6)
    parser.add_argument("--buffer", type=int, default=512, help="transitions in the pre-filled buffer")
    parser.add_argument("--bf16", action="store_true", help="bf16 autocast (mixed_precision=True)")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's)")
    args = parser.parse_args()
    if args.threads is not None:
        torch.set_num_threads(args.threads)

    rng = np.random.default_rng(0)
    transitions = dict(
        frames=rng.integers(0, 256, (args.buffer + 3, 3, args.image_size, args.image_size), dtype=np.uint8),
        actions=rng.uniform(-1, 1, (args.buffer, args.action_dim)).astype(np.float32),
        rewards=rng.uniform(0, 1, args.buffer).astype(np.float32),
    )
    models = {algo.__name__: build(algo, args, transitions) for algo in ALGOS}
    for model in models.values():
        model.train(gradient_steps=args.warmup, batch_size=args.batch_size)

    # wall-clock rate, and the rate in this process's CPU time (robust to other jobs on a shared machine)
    rates: dict[str, list[float]] = {name: [] for name in models}
    cpu_rates: dict[str, list[float]] = {name: [] for name in models}
    names = list(models)
    for r in range(args.rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:  # each round starts one further on
            start, cpu_start = time.perf_counter(), time.process_time()
            models[name].train(gradient_steps=args.steps, batch_size=args.batch_size)
            rates[name].append(args.steps / (time.perf_counter() - start))
            cpu_rates[name].append(args.steps / (time.process_time() - cpu_start))

    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch {args.batch_size}, "
          f"{type(models['PixelSAC'].replay_buffer).__name__}, "
          f"9x{args.image_size}x{args.image_size}, {'bf16 autocast' if args.bf16 else 'fp32'}, "
          f"{args.warmup} warm-up + {args.steps} timed steps x {args.rounds} round(s)")
    base, cpu_base = statistics.median(rates["PixelSAC"]), statistics.median(cpu_rates["PixelSAC"])
    print("| algorithm | steps/s (wall) | ratio to PixelSAC (wall) "
          "| steps/s (CPU time) | ratio to PixelSAC (CPU time) |")
    print("| --- | --- | --- | --- | --- |")
    for name in names:
        rate, cpu_rate = statistics.median(rates[name]), statistics.median(cpu_rates[name])
        print(f"| {name} | {rate:.2f} | {rate / base:.2f} | {cpu_rate:.2f} | {cpu_rate / cpu_base:.2f} |")


if __name__ == "__main__":
    main()
