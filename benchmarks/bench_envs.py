"""Env throughput with and without distraction, and the cost of natural-video compositing.

    python benchmarks/bench_envs.py [--steps 100] [--only dmc,robosuite,highway]

Prints markdown tables: agent steps/s (and frames/s = steps x action repeat) of random actions for
each env, measured one after another in this run; and, per DMC task, the time of one render next to
the time of compositing one natural-video frame onto it (the target is < 10% of the render).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import sb3_rap.envs  # noqa: F401  (registers the ids)
from sb3_rap.envs.backgrounds import BACKGROUNDS, composite
from sb3_rap.envs.dmc import PAPER_TASKS, DMCEnv
from sb3_rap.envs.registration import ROBOSUITE_TASKS, dmc_id, robosuite_id


def steps_per_second(env_id: str, steps: int, **kwargs) -> tuple[float, int]:
    """Agent steps per second of random actions (resets excluded), and the env's action repeat."""
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    env.reset(seed=0)
    elapsed = 0.0
    for _ in range(steps):
        action = env.action_space.sample()
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        elapsed += time.perf_counter() - start
        if terminated or truncated:
            env.reset()
    repeat = env.get_wrapper_attr("action_repeat")
    env.close()
    return steps / elapsed, repeat


def compositing_cost(domain: str, task: str, fast_render: bool, repeats: int) -> tuple[float, float]:
    """Mean seconds of one 84x84 render and of compositing one natural-video frame onto it."""
    env = DMCEnv(domain, task, background="natural", fast_render=fast_render)
    env.reset(seed=0)
    physics, size, camera = env.physics, env.image_size, env.camera_id
    start = time.perf_counter()
    for _ in range(repeats):
        frame = physics.render(size, size, camera_id=camera)
    render = (time.perf_counter() - start) / repeats
    start = time.perf_counter()
    for _ in range(repeats):
        composite(frame, env._background.next(env._rng))
    blend = (time.perf_counter() - start) / repeats
    env.close()
    return render, blend


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=100, help="agent steps per env (robosuite: half)")
    parser.add_argument("--only", default="dmc,robosuite,highway", help="comma-separated families")
    args = parser.parse_args()
    families = set(args.only.split(","))

    print("| env | mode | steps/s | frames/s |\n| --- | --- | ---: | ---: |")
    runs = []
    if "dmc" in families:
        runs += [(dmc_id(d, t, b), b, {}) for d, t in PAPER_TASKS for b in BACKGROUNDS]
        runs += [
            (dmc_id(d, t, "natural"), "natural, fast_render", {"fast_render": True}) for d, t in PAPER_TASKS
        ]
    if "robosuite" in families:
        runs += [
            (robosuite_id(t, d), "distracted" if d else "plain", {"steps": args.steps // 2})
            for t in ROBOSUITE_TASKS
            for d in (False, True)
        ]
    if "highway" in families:
        runs.append(("Highway-pixels-v0", "plain", {}))
    for env_id, mode, kwargs in runs:
        steps = kwargs.pop("steps", args.steps)
        rate, repeat = steps_per_second(env_id, steps, **kwargs)
        print(f"| {env_id} | {mode} | {rate:.1f} | {rate * repeat:.0f} |", flush=True)

    if "dmc" in families:
        print("\n| task | render | ms/render | ms/composite | composite / render |")
        print("| --- | --- | ---: | ---: | ---: |")
        for domain, task in PAPER_TASKS:
            for fast in (False, True):
                render, blend = compositing_cost(domain, task, fast, repeats=max(args.steps // 2, 10))
                name = "fast_render" if fast else "paper (shadows)"
                print(
                    f"| {domain}-{task} | {name} | {1e3 * render:.2f} | {1e3 * blend:.3f} | "
                    f"{100 * blend / render:.1f}% |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
