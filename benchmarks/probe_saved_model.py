"""Probe: what a trained pixel model's embedding and Eq. 15's fit look like on held-out footage.

Loads the models a ``bench_learning.py pixels`` grid saved (its first seed's ``seed<k>.zip``), rolls each
policy out on its task's eval split (the task read from the model's path, ``runs/<task>/<method>/``;
stochastic actions, 2 episodes of 100 agent steps) and
prints ``||z||^2`` of phi(s) (mean and std over the states; a LayerNorm output starts at n), how much
``||z||`` varies from state to state (its coefficient of variation) and whether that scale is the value's
(the Spearman correlation of ``||z||`` with the clipped double Q of the actions taken; section 1ae), and
the final LayerNorm's mean gain. For a RAPSAC model it also prints, on random pairs of those transitions,
the two sides of Eq. 15 in the default's form: ``x = d - gamma d'`` (d' between the dynamics model's
predictions from phi_bar(s)) against the root of the reward-corrected target, their correlation and
root mean square gap, the mean angles, and the share of pairs whose fit would need an angle above pi
(docs/learning.md section 4, pixels).

    python benchmarks/probe_saved_model.py results/bench_learning/pixels_1i_s4/runs/PixelPendulum-natural-v0/*/seed4.zip
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import torch as th
from scipy.stats import spearmanr

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, load_saved_model, saved_models_parser, task_of
from sb3_rap.nn.distances import angle


def rollout(model, task: str, episodes: int = 2, steps: int = 100) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """(observations, actions, rewards) of the policy's stochastic actions on the task's eval split."""
    env = gym.make(task, split="eval", **PIXEL_ENV[task])
    observations, actions, rewards = [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=100 + episode)
        for _ in range(steps):
            action, _ = model.predict(obs, deterministic=False)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            observations.append(obs)
            actions.append(action)
            rewards.append(reward)
            obs = next_obs
            if terminated or truncated:
                break
    return (
        th.as_tensor(np.array(observations)),
        th.as_tensor(np.array(actions), dtype=th.float32),
        th.as_tensor(np.array(rewards), dtype=th.float32)[:, None],
    )


def eq15_fit(model, observations: th.Tensor, actions: th.Tensor, rewards: th.Tensor) -> str:
    objective = model.objective.eval()
    k, gamma = float(objective.current_angle_weight()), model.gamma
    c = 1.0 if objective.units is None else float(objective.units.units()[0])  # the norm unit (fitted units)
    z = model.policy.embed(observations).float()
    mu = objective.dynamics_head(model.policy.embed(observations, target=True).float(), actions)[0]
    sigma = objective.reward_head(z)[1]
    j = th.randperm(len(z), generator=th.Generator().manual_seed(0))
    d_next = objective.distance(mu, mu[j])
    x = objective.distance(z, z[j]) - gamma * d_next
    root = ((rewards - rewards[j]).pow(2) - sigma.pow(2) - sigma[j].pow(2)).clamp_min(0).sqrt()
    norms = z.pow(2).sum(-1, keepdim=True)
    # the angle theta(z_i, z_j) that fits x = root
    asked = (root + gamma * d_next - c * (norms + norms[j])) / k
    correlation = np.corrcoef(x.flatten(), root.flatten())[0, 1]
    return (
        f"  k {k:g}: x mean {x.mean():.2f} against the target root's {root.mean():.2f} "
        f"(correlation {correlation:.2f}, rms gap {(x - root).pow(2).mean().sqrt():.2f}); "
        f"angle of phi(s) {angle(z, z[j]).mean():.2f}, of the predicted next states {angle(mu, mu[j]).mean():.2f}; "
        f"pairs whose fit needs an angle above pi: {(asked > math.pi).float().mean():.2f}"
    )


def main() -> None:
    args = saved_models_parser(__doc__).parse_args()
    for path in args.models:
        method = path.parent.name
        model = load_saved_model(path)
        observations, actions, rewards = rollout(model, task_of(path))
        with th.no_grad():
            z = model.policy.embed(observations).float()
            norms, q = z.pow(2).sum(-1), model.policy.min_q(model.critic, z, actions).flatten()
            scale = norms.sqrt()
            norm_layer = model.policy.critic.features_extractor.head[1]
            print(
                f"{method} ({path.name}): ||z||^2 {norms.mean():.1f} +- {norms.std():.1f} "
                f"(n = {model.features_dim}), ||z|| varies by {scale.std() / scale.mean():.3f} "
                f"(Spearman with Q {spearmanr(scale, q)[0]:+.2f}), "
                f"LayerNorm mean gain {norm_layer.weight.abs().mean():.2f}"
            )
            if getattr(model, "objective", None) is not None and hasattr(model.objective, "dynamics_head"):
                print(eq15_fit(model, observations, actions, rewards))


if __name__ == "__main__":
    main()
