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

import torch

from common import ImageSpaces, fill, make_transitions, ratio_table, time_rounds
from sb3_rap import DBCSAC, RAPSAC, DrQSAC, MICoSAC, PixelSAC

ALGOS = [PixelSAC, RAPSAC, MICoSAC, DBCSAC, DrQSAC]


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

    transitions = make_transitions(args.buffer, args.image_size, args.action_dim)
    env = ImageSpaces(args.image_size, args.action_dim)
    models = {
        algo.__name__: fill(
            algo("CnnPolicy", env, buffer_size=args.buffer, seed=0, device="cpu", mixed_precision=args.bf16),
            transitions,
        )
        for algo in ALGOS
    }
    for model in models.values():
        model.train(gradient_steps=args.warmup, batch_size=args.batch_size)
    runs = {
        name: (lambda m=m: m.train(gradient_steps=args.steps, batch_size=args.batch_size))
        for name, m in models.items()
    }
    rates = time_rounds(runs, args.steps, args.rounds)

    print(
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch {args.batch_size}, "
        f"{type(models['PixelSAC'].replay_buffer).__name__}, "
        f"9x{args.image_size}x{args.image_size}, {'bf16 autocast' if args.bf16 else 'fp32'}, "
        f"{args.warmup} warm-up + {args.steps} timed steps x {args.rounds} round(s)"
    )
    print(ratio_table(rates, "PixelSAC"))


if __name__ == "__main__":
    main()
