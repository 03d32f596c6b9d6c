"""Probe: does a trained pixel model's critic know what a policy that learned does better?

Loads models a ``bench_learning.py pixels`` grid saved (``seed<k>.zip``) and a reference model that learned
(``--reference``). Plays the reference's 10 deterministic evaluation episodes (bench_learning's seeds
10000-10009) on the held-out footage of its task, the same observations for every model, and for each
model prints, on those states: how often its critic's clipped double Q rates the reference's action above
its own actor's, the mean of that difference, the mean gap between the two actions, and the Spearman
correlation of its Q of the reference's action with the reference's discounted return-to-go over the first
half of each episode (the second half's is cut short by the time limit); then the mean over those states of
the range of its Q over 9 actions spread evenly over the action space (a critic flat in the action gives
its actor no direction) and the mean ``||z||^2`` of its embedding. Models saved by ``--trace`` (in
``seed<k>_trace/``) are read too. A critic that prefers the
reference's actions while its actor does not take them places a failure in the actor; one that does not,
in the critic (docs/learning.md section 1u).

    python benchmarks/probe_critic.py <seed7.zip ...> --reference <pixelsac/seed7.zip>
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from scipy.stats import spearmanr

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, embed, load_saved_model, saved_model_name, saved_models_parser, task_of


def reference_episodes(model, task: str, episodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference's observations, actions and discounted returns-to-go (first half of each episode)."""
    env = gym.make(task, split="eval", **PIXEL_ENV[task])
    observations, actions, returns = [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=10_000 + episode)
        episode_obs, episode_actions, rewards, done = [], [], [], False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            episode_obs.append(obs)
            episode_actions.append(action)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(float(reward))
            done = terminated or truncated
        to_go = np.zeros(len(rewards))
        for t in reversed(range(len(rewards))):
            to_go[t] = rewards[t] + (model.gamma * to_go[t + 1] if t + 1 < len(rewards) else 0.0)
        half = len(rewards) // 2
        observations += episode_obs[:half]
        actions += episode_actions[:half]
        returns += list(to_go[:half])
    return np.array(observations), np.array(actions), np.array(returns)


def critic_row(model, observations: np.ndarray, reference_actions: np.ndarray, returns: np.ndarray) -> str:
    policy = model.policy
    with th.no_grad():
        own_actions = np.array([model.predict(obs, deterministic=True)[0] for obs in observations])
        z = embed(model, observations)

        def q(actions: np.ndarray) -> np.ndarray:
            scaled = th.as_tensor(policy.scale_action(actions), dtype=th.float32)
            return policy.min_q(model.critic, z, scaled).squeeze(1).numpy()

        q_reference, q_own = q(reference_actions), q(own_actions)
        grid = [np.full_like(reference_actions, a) for a in np.linspace(-1, 1, 9)]  # in [low, high] units
        q_grid = np.stack([q(policy.unscale_action(a)) for a in grid])
    gap = q_reference - q_own
    return (
        f"| {(gap > 0).mean():.2f} | {gap.mean():.2f} | {np.abs(reference_actions - own_actions).mean():.2f} "
        f"| {spearmanr(q_reference, returns).statistic:.2f} | {np.ptp(q_grid, axis=0).mean():.2f} "
        f"| {z.pow(2).sum(1).mean():.0f} |"
    )


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--reference", type=Path, required=True, help="a seed<k>.zip that learned")
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    th.set_num_threads(1)
    reference = load_saved_model(args.reference)
    observations, actions, returns = reference_episodes(reference, task_of(args.reference), args.episodes)
    print(f"reference: {saved_model_name(args.reference)}, {len(observations)} states\n")
    print(
        "| model | Q prefers the reference's action | mean Q(ref) - Q(own) | mean abs action gap "
        "| Spearman of Q(ref) with the return-to-go | Q's range over actions | ||z||^2 |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for path in args.models:
        model = load_saved_model(path)
        print(f"| {saved_model_name(path)} " + critic_row(model, observations, actions, returns))


if __name__ == "__main__":
    main()
