"""Probe: does the RAP step's own Adam step on the encoder delay learning? (docs/learning.md section 6)

Algorithm 1 steps the encoder twice per update, once with the critic's Adam and once with the
objective's; Adam's steps have the learning rate's size whatever the loss's scale, so the RAP step
moves the encoder as far as the critic's. Here the objective's Adam steps the encoder with
``scale`` x the learning rate (its heads keep the full rate): 1 is RAPSAC's default, 0 leaves the
encoder to the critic alone. State Pendulum, the learning benchmark's settings, 10 evaluation
episodes after every 1000 agent steps; one JSON line per seed.

    python benchmarks/probe_aux_step.py --scale 1.0 0.1 0.0 --seeds 0 1 2 3 4 --steps 3000
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import torch

from bench_learning import STATE_KWARGS, evaluate
from sb3_rap import RAPSAC


class ScaledAuxStepRAPSAC(RAPSAC):
    """RAPSAC whose objective optimiser steps the encoder at ``aux_encoder_scale`` x the learning rate."""

    aux_encoder_scale = 1.0

    def _setup_model(self) -> None:
        super()._setup_model()
        encoder, heads = list(self.policy.encoder.parameters()), list(self.objective.parameters())
        # torch's plain Adam in two groups (the default objective optimiser is one fused Adam)
        self.objective_optimizer = torch.optim.Adam(
            [{"params": encoder}, {"params": heads}], lr=self.lr_schedule(1)
        )

    def _update_learning_rate(self, optimizers) -> None:
        super()._update_learning_rate(optimizers)
        self.objective_optimizer.param_groups[0]["lr"] *= self.aux_encoder_scale


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scale", nargs="+", type=float, default=[1.0, 0.1, 0.0])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    for scale in args.scale:
        ScaledAuxStepRAPSAC.aux_encoder_scale = scale
        for seed in args.seeds:
            env, eval_env = gym.make("Pendulum-v1"), gym.make("Pendulum-v1")
            model = ScaledAuxStepRAPSAC("MlpPolicy", env, seed=seed, device="cpu", **STATE_KWARGS)
            start, curve = time.time(), []
            for _ in range(args.steps // 1000):
                model.learn(1000, reset_num_timesteps=False)
                curve.append(round(evaluate(model, eval_env, 10, 10_000), 1))
            line = dict(scale=scale, seed=seed, returns=curve, seconds=round(time.time() - start))
            print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
