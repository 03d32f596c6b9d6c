"""Environment frames per second of whole training runs (``learn()``), RAPSAC against SB3's SAC, and
where the time goes.

Each variant trains on a fresh ``DMC-cartpole-swingup-natural-v0`` (84x84, natural-video background,
action repeat 8) for ``--learning-starts`` random steps and ``--updates`` more steps with one gradient
step each (batch 128), then evaluates ``--eval-episodes`` episodes on the held-out footage
(``DistractionEvalCallback``). Both renderers are measured, the paper's (shadows, multisampling) and
``fast_render=True``; all variants run one after another in the same process.

Variants: ``SB3 SAC CnnPolicy`` (stable_baselines3.SAC, NatureCNN, batch 128), ``RAPSAC fp32`` (the
defaults) and ``RAPSAC bf16`` (``mixed_precision=True``).

The breakdown comes from timing wrappers put around the pieces of the training env and the model:

- rendering: the training env's MuJoCo ``physics.render``;
- compositing: the rest of ``DMCEnv._observe`` (next video frame, background mask, ``np.where``);
- physics and wrappers: the rest of the VecEnv's ``step`` (suite steps, frame stack, resets, Monitor);
- acting: ``_sample_action`` (random before learning starts, then the policy's forward pass);
- buffer add / buffer sample: ``replay_buffer.add`` / ``replay_buffer.sample``;
- update: ``model.train`` without its buffer samples;
- logging: ``_dump_logs``; evaluation: the callback's ``evaluate`` (its env's rendering included);
- other: the rest of ``learn()`` (SB3's rollout loop, callbacks, storing the transition).

    MUJOCO_GL=egl python benchmarks/bench_learn.py                       # 100 random + 50 update steps
    MUJOCO_GL=egl python benchmarks/bench_learn.py --learning-starts 200 --updates 200
    MUJOCO_GL=egl python benchmarks/bench_learn.py --device cuda         # the models on a GPU

On CUDA each timed piece waits for the device's queued work before its timer stops, so the update's
GPU time is counted in the update and not in whatever runs next.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.monitor import Monitor

import sb3_rap.envs  # noqa: F401  (registers the ids)
from common import check_device, synchronize
from sb3_rap import RAPSAC
from sb3_rap.callbacks import DistractionEvalCallback

ENV_ID = "DMC-cartpole-swingup-natural-v0"
PIECES = (
    "rendering",
    "compositing",
    "physics and wrappers",
    "acting",
    "buffer add",
    "buffer sample",
    "update",
    "logging",
    "evaluation",
    "other",
)


class Stopwatch:
    """Seconds spent inside wrapped methods, by name."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    def wrap(self, owner: Any, attr: str, name: str) -> None:
        inner = getattr(owner, attr)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                synchronize()
                self.seconds[name] += time.perf_counter() - start

        setattr(owner, attr, timed)


def variants(common: dict[str, Any]) -> dict[str, Callable[[gym.Env], Any]]:
    return {
        "SB3 SAC CnnPolicy": lambda env: SAC("CnnPolicy", env, batch_size=128, **common),
        "RAPSAC fp32": lambda env: RAPSAC("CnnPolicy", env, **common),
        "RAPSAC bf16": lambda env: RAPSAC("CnnPolicy", env, mixed_precision=True, **common),
    }


def timed_learn(
    make: Callable[[gym.Env], Any], fast_render: bool, args: argparse.Namespace
) -> tuple[float, dict]:
    """Train one variant; :return: environment frames per second of ``learn()`` and seconds per piece."""
    model = make(gym.make(ENV_ID, fast_render=fast_render))
    model.set_logger(Logger(folder=None, output_formats=[]))
    eval_env = Monitor(gym.make(ENV_ID, split="eval", fast_render=fast_render))
    callback = DistractionEvalCallback(eval_env, eval_freq=10**9, n_eval_episodes=args.eval_episodes)

    watch = Stopwatch()
    dmc = model.get_env().envs[0].unwrapped
    watch.wrap(dmc._env.physics, "render", "render")
    watch.wrap(dmc, "_observe", "observe")
    watch.wrap(model.env, "step", "env step")
    watch.wrap(model, "_sample_action", "acting")
    watch.wrap(model.replay_buffer, "add", "buffer add")
    watch.wrap(model.replay_buffer, "sample", "buffer sample")
    watch.wrap(model, "train", "train")
    watch.wrap(model, "_dump_logs", "logging")
    watch.wrap(callback, "evaluate", "evaluation")

    steps = args.learning_starts + args.updates
    start = time.perf_counter()
    model.learn(steps, callback=callback, log_interval=1)
    synchronize()
    total = time.perf_counter() - start
    s = watch.seconds
    pieces = {
        "rendering": s["render"],
        "compositing": s["observe"] - s["render"],
        "physics and wrappers": s["env step"] - s["observe"],
        "acting": s["acting"],
        "buffer add": s["buffer add"],
        "buffer sample": s["buffer sample"],
        "update": s["train"] - s["buffer sample"],
        "logging": s["logging"],
        "evaluation": s["evaluation"],
    }
    pieces["other"] = total - sum(pieces.values())
    pieces["total"] = total
    frames = model.num_timesteps * dmc.action_repeat
    return frames / total, pieces


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--learning-starts", type=int, default=100, help="random agent steps before updates")
    parser.add_argument("--updates", type=int, default=50, help="agent steps with one gradient step each")
    parser.add_argument("--eval-episodes", type=int, default=1)
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's)")
    parser.add_argument("--device", default="cpu", help="torch device of every variant, e.g. cuda")
    args = parser.parse_args()
    check_device(args.device)
    if args.threads is not None:
        torch.set_num_threads(args.threads)
    steps = args.learning_starts + args.updates
    common = dict(buffer_size=steps, learning_starts=args.learning_starts, seed=0, device=args.device)

    print(
        f"torch {torch.__version__}, {args.device}, {torch.get_num_threads()} threads, {ENV_ID} 84x84, "
        f"{args.learning_starts} random + {args.updates} update steps, {args.eval_episodes} eval episode(s)"
    )
    for fast_render in (False, True):
        results = {name: timed_learn(make, fast_render, args) for name, make in variants(common).items()}
        base = results["SB3 SAC CnnPolicy"][0]
        print(f"\n### {'fast_render' if fast_render else 'paper rendering'}\n")
        print("| variant | frames/s | ratio to SB3 SAC CnnPolicy | learn() s |\n| --- | --- | --- | --- |")
        for name, (fps, pieces) in results.items():
            print(f"| {name} | {fps:.1f} | {fps / base:.2f} | {pieces['total']:.1f} |")
        print("\n| piece | " + " | ".join(f"{name} s (share)" for name in results) + " |")
        print("| --- |" + " --- |" * len(results))
        for piece in PIECES:
            cells = [f"{p[piece]:.2f} ({p[piece] / p['total']:.0%})" for _, p in results.values()]
            print(f"| {piece} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
