"""Probe: does one update's RAP gradient, or its TD gradient, squeeze what the torque does in phi?

For each model (a ``bench_learning.py pixels`` grid's ``seed<k>.zip`` or a ``--trace`` checkpoint) it
takes batches of 128 of the model's own transitions (its stochastic policy on ``--episodes`` episodes of
the training footage, seeds 20000 on) and computes, at the model's parameters, the encoder's gradient of
the critic's TD loss and of the objective's loss (the RAP term; the heads read z detached). It gives the
first-order change of the log mean distance of phi over three sets of pairs that one step of the saved
critic Adam along each gradient would make (its learning rate over the square root of the saved second
moments; momentum left out), in 1e-4 per update, mean [std] over the batches:

- *torque* pairs (``probe_action_consequences.py``): from each state along the reference's held-out
  episodes, one step with the torque -1 and one with +1;
- *distractor* pairs (``probe_distractor_invariance.py``): the same agent state, the distractor moved;
- *spread*: random pairs of the reference's states; and ``log R`` = log torque - log spread.

A negative change of ``log R`` squeezes the torque's consequences relative to the spread between states.
``--variants`` adds the RAP term with one of its parts changed (docs/learning.md section 1y).

    python benchmarks/probe_gradient_on_torque.py <seed15_trace/step*.zip ...> --reference <seed13.zip>
"""

from __future__ import annotations

from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import ReplayBufferSamples

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, load_saved_model, saved_model_name, saved_models_parser, task_of
from probe_action_consequences import torque_pairs
from probe_distractor_invariance import paired_observations


def own_transitions(model, task: str, episodes: int) -> ReplayBufferSamples:
    """Transitions of the model's stochastic policy on the training footage, as a replay batch."""
    env = gym.make(task, split="train", **PIXEL_ENV[task])
    columns = defaultdict(list)
    for episode in range(episodes):
        obs, _ = env.reset(seed=20_000 + episode)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=False)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            columns["obs"].append(obs)
            columns["next"].append(next_obs)
            for key, value in (
                ("act", model.policy.scale_action(action)),
                ("done", terminated),
                ("rew", reward),
            ):
                columns[key].append(np.asarray(value, dtype=np.float32))
            obs, done = next_obs, terminated or truncated

    def tensor(key: str) -> th.Tensor:
        value = th.as_tensor(np.stack(columns[key]))
        return value if value.dim() > 1 else value[:, None]  # rewards and dones as columns

    return ReplayBufferSamples(tensor("obs"), tensor("act"), tensor("next"), tensor("done"), tensor("rew"))


def log_distances(model, pairs: list[tuple[th.Tensor, th.Tensor]]) -> th.Tensor:
    """log mean ||phi(x) - phi(y)|| over each set of pairs (x, y), with gradient."""
    return th.stack(
        [
            (model.policy.embed(x).float() - model.policy.embed(y).float()).norm(dim=1).mean().log()
            for x, y in pairs
        ]
    )


def adam_scale(model, params: list[th.nn.Parameter]) -> list[th.Tensor]:
    """lr / (sqrt(v_hat) + eps) of the critic's Adam for each parameter (its saved second moments)."""
    optimizer = model.critic.optimizer
    group = optimizer.param_groups[0]
    scales = []
    for param in params:
        state = optimizer.state[param]
        if "exp_avg_sq" not in state:
            raise SystemExit("a model saved before its first update has no Adam moments: leave it out")
        v_hat = state["exp_avg_sq"] / (1 - group["betas"][1] ** float(state["step"]))
        scales.append(group["lr"] / (v_hat.sqrt() + group["eps"]))
    return scales


# counterfactual RAP terms on the same batch: attributes of the objective (or of the model) to change
VARIANTS: dict[str, dict] = {
    "RAP": {},
    "RAP, learned_dynamics=False": dict(learned_dynamics=False, needs_target_embedding=False),
    "RAP, reward_correction=False": dict(reward_correction=False),
    "RAP, reward term only (gamma=0)": dict(model_gamma=0.0),
    "RAP, next-state term only (r=0)": dict(reward_correction=False, zero_rewards=True),
}


@contextmanager
def patched(model, changes: dict):
    """The model with ``changes`` made to its objective (``model_gamma``: to the model's gamma) for the
    duration; ``zero_rewards`` is applied to the batch by the caller."""
    changes = {k: v for k, v in changes.items() if k != "zero_rewards"}
    owners = {k: (model, "gamma") if k == "model_gamma" else (model.objective, k) for k in changes}
    before = {k: getattr(owner, name) for k, (owner, name) in owners.items()}
    for k, (owner, name) in owners.items():
        setattr(owner, name, changes[k])
    try:
        yield
    finally:
        for k, (owner, name) in owners.items():
            setattr(owner, name, before[k])


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--reference", type=Path, required=True, help="a seed<k>.zip that learned")
    parser.add_argument("--episodes", type=int, default=6, help="episodes of the model's own transitions")
    parser.add_argument("--batches", type=int, default=8, help="batches of 128 drawn from them")
    parser.add_argument("--variants", action="store_true", help="also the counterfactual RAP terms")
    args = parser.parse_args()
    th.set_num_threads(1)
    th.manual_seed(0)
    task = task_of(args.reference)
    states, low, high = torque_pairs(load_saved_model(args.reference), task, 5, 50)
    shuffled = states[np.random.default_rng(0).permutation(len(states))]
    distractor = paired_observations(task, 8, 20)  # 160 pairs: the same state, another distractor
    pair_sets = [(low, high), (distractor["base"], distractor["distractor"]), (states, shuffled)]
    print(f"{len(states)} torque pairs along {args.reference}; mean [std] over {args.batches} batches")
    print("(first-order change of each log distance by one Adam step along the gradient, in 1e-4)\n")
    print(
        "| model | log R | gradient | d log torque | d log distractor | d log spread | d log R | step / TD step |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for path in args.models:
        model = load_saved_model(path)
        if model.objective is not None:
            model.objective.eval()  # the running units and moments stay as saved
        params = list(model.policy.encoder.parameters())
        tensors = [tuple(model.policy.obs_to_tensor(o)[0] for o in pair) for pair in pair_sets]
        distances = log_distances(model, tensors)
        ups = [th.autograd.grad(d, params, retain_graph=True) for d in distances]
        transitions = own_transitions(model, task_of(path), args.episodes)
        ent_coef = th.exp(model.log_ent_coef.detach()) if model.log_ent_coef is not None else th.tensor(0.0)
        scales = adam_scale(model, params)
        sources = ["TD"] + ([*VARIANTS] if args.variants else ["RAP"]) * (model.objective is not None)
        changes, norms = np.zeros((len(sources), args.batches, 3)), np.zeros((len(sources), args.batches))
        for b in range(args.batches):
            index = th.randint(len(transitions.rewards), (128,))
            data = ReplayBufferSamples(*(column[index] for column in transitions[:5]))
            for i, source in enumerate(sources):
                variant = VARIANTS.get(source, {})
                batch = data._replace(rewards=0 * data.rewards) if variant.get("zero_rewards") else data
                with patched(model, variant):
                    _, _, critic_loss, aux_loss = model._losses(batch, ent_coef, defaultdict(list))
                grads = th.autograd.grad(
                    critic_loss if source == "TD" else aux_loss, params, allow_unused=True
                )
                steps = [-s * (th.zeros_like(s) if g is None else g) for s, g in zip(scales, grads)]
                for j, up in enumerate(ups):  # first order: the change of each log distance
                    changes[i, b, j] = sum((u * s).sum() for u, s in zip(up, steps)).item() * 1e4
                norms[i, b] = th.cat([s.flatten() for s in steps]).norm().item()
        ratio = (distances[0] - distances[2]).item()
        for i, source in enumerate(sources):
            columns = (*changes[i].T, changes[i, :, 0] - changes[i, :, 2])
            cells = " | ".join(f"{v.mean():+.1f} [{v.std():.1f}]" for v in columns)
            step = (norms[i] / norms[0]).mean()
            print(f"| {saved_model_name(path)} | {ratio:.3f} | {source} | {cells} | {step:.4f} |", flush=True)


if __name__ == "__main__":
    main()
