"""Probe: how an objective moves the encoder's final LayerNorm and the embedding's direction.

Trains one method on the pixel Pendulum with bench_learning's pixel settings (or, with ``--task``, on
another of its tasks with that task's settings) and prints, every 250
agent steps, on a replay batch of 256: ``||z||^2``, the squared norm of the mean embedding, the share of
``||z||^2`` in the 10% of dimensions with the largest LayerNorm gain, the LayerNorm's input variance and
the share of its normalised input in the 10% of dimensions with the smallest gain, its ``||bias||^2`` and
mean gain, and the collapse diagnostics (docs/learning.md, section 1b). For RAPSAC it also prints the two
sides of Eq. 15 on random pairs: the mean angle theta of phi(s), of the dynamics model's predicted next
states and ``||mu_P||^2``, the mean ``d - gamma d'``, the mean reward term ``|r_i - r_j|``, the reward head's mean sigma and the mean
signed root of Eq. 15's target (its reward correction as the objective has it) and the share of
pairs whose corrected target is negative
(docs/learning.md, section 1g); with fitted units (section 1l) the norm unit c, and k is the angle unit;
and the two parts of Eq. 15's residual with their fit to the target (``unit_fit_terms``, section 1m).

    python benchmarks/probe_layernorm.py rapsac+angle_weight=1e-05 --seed 0 --steps 2500
    python benchmarks/probe_layernorm.py rapsac+metric_units=fixed --task InvertedDoublePendulum-v5 \
        --steps 4000 --every 1000
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, PIXEL_KWARGS, PIXEL_TASKS, STATE_KWARGS, evaluate, make_model
from sb3_rap.nn.collapse import collapse_diagnostics
from sb3_rap.nn.distances import angle, rap_distance_parts
from sb3_rap.nn.losses import rap_target, signed_root
from sb3_rap.objectives.rap import RAPObjective


def layernorm_row(model, step: int) -> dict:
    data = model.replay_buffer.sample(256)
    encoder = model.policy.critic.features_extractor
    norm = encoder.head[1]
    with th.no_grad():
        z = model.policy.embed(data.observations).float()
        order = norm.weight.abs().argsort(descending=True)
        top_gain, low_gain = order[: max(1, z.shape[1] // 10)], order[-max(1, z.shape[1] // 10) :]
        squared = z.pow(2)
        trunk, _ = model.policy.trunk_and_embed(data.observations)
        pre = encoder.head[0](trunk).float()  # the LayerNorm's input
        normalised = th.nn.functional.layer_norm(pre, pre.shape[-1:], eps=norm.eps).pow(2)
        return {
            "step": step,
            "z_norm2": float(squared.sum(1).mean()),
            "input_var": float(pre.var(1, unbiased=False).mean()),
            "low_gain_input_share": float(normalised[:, low_gain].sum(1).mean() / normalised.sum(1).mean()),
            "mean_z_norm2": float(z.mean(0).pow(2).sum()),
            "top_gain_share": float(squared[:, top_gain].sum(1).mean() / squared.sum(1).mean()),
            "bias_norm2": float(norm.bias.pow(2).sum()),
            "gain_mean": float(norm.weight.mean()),
            **collapse_diagnostics(z),
            **rap_terms(model, data, z),
        }


def rap_terms(model, data, z) -> dict:
    """Both sides of Eq. 15 on random pairs, without absorbing states (RAPSAC
    only); the next states are predicted from phi_bar(s), the default preset's next-state encoder."""
    objective = model.objective
    if not isinstance(objective, RAPObjective):
        return {}
    z_target = model.policy.embed(data.observations, target=True).float()
    mu_next = objective.dynamics_head(z_target, data.actions)[0]
    j = th.randperm(z.shape[0])
    d = objective.distance(z, z[j])
    d_next = objective.distance(mu_next, mu_next[j])
    rewards = data.rewards.squeeze(-1)
    sigma = objective.reward_head(z)[1].squeeze(-1)
    target = rap_target(rewards, rewards[j], sigma, sigma[j], objective.reward_correction)
    units = {} if objective.units is None else {"norm_unit": float(objective.units.units()[0])}
    return {
        **units,
        **unit_fit_terms(z, mu_next, j, target, model.gamma),
        "k": float(objective.current_angle_weight()),
        "theta": float(angle(z, z[j]).mean()),
        "theta_next": float(angle(mu_next, mu_next[j]).mean()),
        "mu_next_norm2": float(mu_next.pow(2).sum(1).mean()),
        "d_minus_gamma_d_next": float((d - model.gamma * d_next).mean()),
        "reward_gap": float((rewards - rewards[j]).abs().mean()),
        "reward_sigma": float(sigma.mean()),
        "root_target": float(signed_root(target).mean()),
        "negative_target_share": float((target < 0).float().mean()),
    }


def unit_fit_terms(z, mu_next, j, target, gamma: float) -> dict:
    """How Eq. 15's residual parts fit the target's signed root y on this batch: the mean and std of
    ``x_norm = ||z_i||^2 + ||z_j||^2 - gamma (same of the predicted next states)`` and of
    ``x_angle = theta - gamma theta'``, their correlations with y, and the least-squares fit of y on
    ``(x_norm, x_angle, 1)``: if the norm part's mean carries an error the rewards do not explain, the
    fit without the constant pushes the norm unit down to absorb it (docs/learning.md section 1l)."""
    norm_now, angle_now = rap_distance_parts(z, z[j])
    norm_next, angle_next = rap_distance_parts(mu_next, mu_next[j])
    a, b = norm_now - gamma * norm_next, angle_now - gamma * angle_next
    y = signed_root(target)
    design = th.stack([a, b, th.ones_like(a)], 1).double()
    c1, k1, b1 = th.linalg.lstsq(design, y.double().unsqueeze(1)).solution.squeeze(1).tolist()
    return {
        "x_norm_mean": float(a.mean()),
        "x_norm_std": float(a.std()),
        "x_angle_mean": float(b.mean()),
        "x_angle_std": float(b.std()),
        "corr_norm_y": float(th.corrcoef(th.stack([a, y]))[0, 1]),
        "corr_angle_y": float(th.corrcoef(th.stack([b, y]))[0, 1]),
        "fit_with_constant": [round(c1, 4), round(k1, 4), round(b1, 4)],
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("method", help="a bench_learning method label, e.g. rapsac+angle_weight=1e-05")
    parser.add_argument("--task", default=PIXEL_TASKS[0], help="a pixel task of PIXEL_ENV or a state task")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=2500)
    parser.add_argument("--every", type=int, default=250)
    args = parser.parse_args()
    th.set_num_threads(1)
    pixels = args.task in PIXEL_ENV
    env_kwargs = PIXEL_ENV.get(args.task, {})
    env = gym.make(args.task, **env_kwargs)
    eval_env = gym.make(args.task, **env_kwargs, **({"split": "eval"} if pixels else {}))
    kwargs = PIXEL_KWARGS if pixels else STATE_KWARGS
    model = make_model(args.method, env, args.seed, kwargs)
    learning_starts = kwargs["learning_starts"]

    class Probe(BaseCallback):
        def _on_step(self) -> bool:
            step = self.num_timesteps
            if step % args.every == 0 and step >= learning_starts:
                row = layernorm_row(model, step)
                if step % 1000 == 0:
                    row["return"] = evaluate(model, eval_env, 5, 10_000)
                print(json.dumps(row), flush=True)
            return True

    model.learn(args.steps, callback=Probe())


if __name__ == "__main__":
    main()
