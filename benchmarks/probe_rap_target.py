"""Probe: what Eq. 15 asks of the embedding over a whole pixel run, without changing the run.

Reruns one bench_learning pixel run exactly (same settings, same evaluations, same random streams:
the probe saves and restores numpy's and torch's global RNG states around its own sampling) and
prints every ``--every`` agent steps, on a replay batch of 256 and random pairs: the mean reward, the
share of pairs whose rewards differ by less than 1, the reward head's mean sigma, the reward-corrected
target ``|r_i - r_j|^2 - sigma_i^2 - sigma_j^2`` (mean, the share <= 0, the mean of its root), ``x = d - gamma d'``
of the default's next-state term (from phi_bar(s), no absorbing states) and its norm part
``||z_i||^2 + ||z_j||^2 - gamma (||mu_i'||^2 + ||mu_j'||^2)``, the shares of pairs with x < 0 and
near each root of Eq. 15's square (x = -sqrt(target) or +sqrt(target)), the mean angle of phi(s), the mean
cosine and effective rank; the return after every 1000 steps (docs/learning.md section 1h).
From ``--fine-from`` on it prints every ``--fine-every`` steps, adding the last update's losses and, per
optimiser, the gradient norm it stepped on and how far it moved the encoder.

    python benchmarks/probe_rap_target.py rapsac --seed 3 --set mixed_precision=False
    python benchmarks/probe_rap_target.py rapsac --task Pendulum-v1 --seed 3 --fine-from 3000
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import (
    PIXEL_ENV,
    PIXEL_KWARGS,
    STATE_KWARGS,
    embeddings,
    evaluate,
    make_model,
    with_overrides,
)
from sb3_rap.nn.collapse import collapse_diagnostics
from sb3_rap.nn.distances import angle


class StepSizes:
    """Per optimiser: the norm of the gradient it steps on and of the encoder's move, at its last step."""

    def __init__(self, model) -> None:
        self.encoder = list(model.policy.encoder.parameters())
        self.values: dict[str, float] = {}
        self._before: list[th.Tensor] = []
        optimizers = {"critic": model.critic.optimizer, "objective": model.objective_optimizer}
        for name, optimizer in optimizers.items():
            optimizer.register_step_pre_hook(lambda opt, *_, name=name: self._pre(name, opt))
            optimizer.register_step_post_hook(lambda opt, *_, name=name: self._post(name))

    def _pre(self, name: str, optimizer) -> None:
        grads = [p.grad for group in optimizer.param_groups for p in group["params"] if p.grad is not None]
        self.values[f"{name}_grad_norm"] = float(th.linalg.vector_norm(th.stack([g.norm() for g in grads])))
        self._before = [p.detach().clone() for p in self.encoder]

    def _post(self, name: str) -> None:
        moves = [(p.detach() - q).norm() for p, q in zip(self.encoder, self._before)]
        self.values[f"{name}_encoder_move"] = float(th.linalg.vector_norm(th.stack(moves)))


def eq15_row(model, rng: np.random.Generator, generator: th.Generator) -> dict:
    """Both sides of Eq. 15 on a batch drawn with the probe's own generators."""
    objective, buffer = model.objective, model.replay_buffer
    data = buffer._get_samples(rng.integers(0, buffer.size(), 256))
    with th.no_grad():
        z = model.policy.embed(data.observations).float()
        z_target = model.policy.embed(data.observations, target=True).float()
        mu_next = objective.dynamics_head(z_target, data.actions)[0]
        sigma_r = objective.reward_head(z)[1].squeeze(-1)
        j = th.randperm(z.shape[0], generator=generator)
        rewards = data.rewards.squeeze(-1)
        gap = (rewards - rewards[j]).abs()
        target = gap.pow(2) - sigma_r.pow(2) - sigma_r[j].pow(2)
        d = objective.distance(z, z[j])
        d_next = objective.distance(mu_next, mu_next[j])
        x = d - model.gamma * d_next
        # Def. 5.4 splits x into its norm part and its angle part, k (theta - gamma theta')
        norms = z.pow(2).sum(-1) + z[j].pow(2).sum(-1)
        norms_next = mu_next.pow(2).sum(-1) + mu_next[j].pow(2).sum(-1)
        root = target.clamp_min(0).sqrt()
        return {
            "reward_mean": float(rewards.mean()),
            "pairs_gap_below_1": float((gap < 1).float().mean()),
            "reward_sigma_mean": float(sigma_r.mean()),
            "target_mean": float(target.mean()),
            "target_nonpositive": float((target <= 0).float().mean()),
            "d_minus_gamma_d_next": float(x.mean()),
            # Eq. 15 fits x^2 to the target: x = +root (the operator's sign, d >= gamma d') or -root
            "x_norm_part": float((norms - model.gamma * norms_next).mean()),
            "target_root_mean": float(root.mean()),
            "x_negative": float((x < 0).float().mean()),
            "x_below_minus_half_root": float((x < -0.5 * root).float().mean()),
            "x_above_half_root": float((x > 0.5 * root).float().mean()),
            "theta": float(angle(z, z[j]).mean()),
            **collapse_diagnostics(z),
        }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("method", help="a bench_learning method label (an objective with RAP's heads)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--task", default="PixelPendulum-natural-v0", help="a bench_learning task id")
    parser.add_argument("--every", type=int, default=250)
    parser.add_argument("--fine-from", type=int, help="print every --fine-every steps from this step on")
    parser.add_argument("--fine-every", type=int, default=10)
    parser.add_argument("--set", nargs="*", default=[], help="key=value overrides, as bench_learning's")
    args = parser.parse_args()
    th.set_num_threads(1)
    pixels = args.task in PIXEL_ENV
    kwargs = with_overrides(PIXEL_KWARGS if pixels else STATE_KWARGS, args.set)
    env_kwargs = PIXEL_ENV.get(args.task, {})
    env = gym.make(args.task, **env_kwargs)
    eval_env = gym.make(args.task, **env_kwargs, **(dict(split="eval") if pixels else {}))
    model = make_model(args.method, env, args.seed, kwargs)
    steps = StepSizes(model)
    rng, generator = np.random.default_rng(12345), th.Generator().manual_seed(12345)

    class Probe(BaseCallback):
        def _on_step(self) -> bool:
            step = self.num_timesteps
            row: dict = {"step": step}
            if step % 1000 == 0:  # bench_learning's evaluation, in its order (it samples the buffer)
                row["return"] = evaluate(model, eval_env, 10, 10_000)
                collapse_diagnostics(embeddings(model))
            fine = args.fine_from is not None and step >= args.fine_from and step % args.fine_every == 0
            if (step % args.every == 0 or fine) and step >= kwargs["learning_starts"]:
                if fine:
                    logged = model.logger.name_to_value
                    row.update({k.removeprefix("train/"): v for k, v in logged.items() if "loss" in k})
                    row.update(steps.values)
                np_state, th_state = np.random.get_state(), th.random.get_rng_state()
                row.update(eq15_row(model, rng, generator))
                np.random.set_state(np_state)
                th.random.set_rng_state(th_state)
            if len(row) > 1:
                print(
                    json.dumps({k: float(f"{v:.4g}") if isinstance(v, float) else v for k, v in row.items()}),
                    flush=True,
                )
            return True

    model.learn(args.steps, callback=Probe())


if __name__ == "__main__":
    main()
