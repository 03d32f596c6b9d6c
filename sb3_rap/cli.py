"""Command line: ``python -m sb3_rap.cli demo`` (also installed as ``sb3-rap``)."""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

DEMO_ENV = "DMC-cartpole-swingup-natural-v0"


def demo(args: argparse.Namespace) -> dict:
    """Train RAPSAC on a distracted DMC task for a short budget, evaluate it on the held-out
    footage, print the result and save model + result under ``args.out``."""
    import gymnasium as gym
    import torch
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    import sb3_rap.envs  # noqa: F401  (registers the ids)
    from sb3_rap import RAPSAC

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env_kwargs = dict(image_size=args.image_size)
    env = Monitor(gym.make(args.env, **env_kwargs))
    model = RAPSAC(
        "CnnPolicy", env, buffer_size=max(args.timesteps, 1000), learning_starts=args.learning_starts,
        mixed_precision=args.bf16, seed=args.seed, verbose=0, device="auto",
    )
    print(f"training RAPSAC on {args.env} ({args.image_size}x{args.image_size}, action repeat "
          f"{env.get_wrapper_attr('action_repeat')}) for {args.timesteps} agent steps on {model.device}"
          f"{' with bf16 autocast' if args.bf16 else ''}")
    start = time.perf_counter()
    model.learn(args.timesteps, progress_bar=True)
    train_seconds = time.perf_counter() - start
    model.save(out / "rapsac")

    eval_env = Monitor(gym.make(args.env, split="eval", **env_kwargs))
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=args.eval_episodes, deterministic=True)
    result = {
        "algo": "RAPSAC",
        "env": args.env,
        "agent_steps": model.num_timesteps,
        "env_frames": model.num_timesteps * env.get_wrapper_attr("action_repeat"),
        "gradient_steps": model._n_updates,
        "eval_split": "eval",
        "eval_episodes": args.eval_episodes,
        "eval_return_mean": float(mean),
        "eval_return_std": float(std),
        "train_seconds": round(train_seconds, 1),
        "torch": torch.__version__,
    }
    (out / "result.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    print(f"saved {out / 'rapsac.zip'} and {out / 'result.json'}")
    return result


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-rap", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo", help="train RAPSAC on a distracted DMC task (short budget) and evaluate it")
    p.add_argument("--env", default=DEMO_ENV)
    p.add_argument("--timesteps", type=int, default=1000, help="agent steps (x action repeat = env frames)")
    p.add_argument("--learning-starts", type=int, default=250)
    p.add_argument("--image-size", type=int, default=84)
    p.add_argument("--eval-episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bf16", action=argparse.BooleanOptionalAction, default=True,
                   help="bf16 autocast for the updates (default on; --no-bf16 for the fp32 reference)")
    p.add_argument("--out", default="results/demo")
    p.set_defaults(func=demo)
    return parser


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    args.func(args)


if __name__ == "__main__":
    main()
