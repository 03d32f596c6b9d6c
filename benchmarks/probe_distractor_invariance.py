"""Probe: does a trained pixel model's embedding ignore the distractor pendulum?

The paper's claim for a behavioural metric is that states which differ only in what neither the
rewards nor the dynamics of the agent depend on are embedded close together. This probe builds such
pairs on ``PixelPendulum-natural-distractor-v0``'s held-out footage: two copies of one episode (same
seed: same footage, same agent, same actions) in which the second copy's distractor gets another angle,
velocity and pivot (*distractor pairs*); and, as the yardstick, two copies in which the second copy's
agent pendulum gets another angle and velocity (*agent pairs*). For each model it prints, over the pairs
of ``--episodes`` episodes of ``--steps`` random actions:

- the mean Euclidean distance of the embeddings phi(s) over distractor pairs, relative to agent pairs;
- the same for the angle between the embeddings, and for the actor's input (its head over the trunk);
- the mean |Q(s, a) - Q(s', a)| of the critic (clipped double Q, at the action taken) over distractor
  pairs, relative to agent pairs.

A ratio of 0 is an embedding (or critic) blind to the distractor, 1 one that moves as much for the
distractor as for the agent's own state (docs/learning.md section 1o). The task is read from each
model's path and must have a distractor.

    python benchmarks/probe_distractor_invariance.py \
        results/bench_learning/distractor/runs/PixelPendulum-natural-distractor-v0/*/seed0.zip
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, load_saved_model, saved_models_parser, task_of
from sb3_rap.nn.distances import angle


def paired_observations(task: str, episodes: int, steps: int) -> dict[str, np.ndarray]:
    """The observations of the base copies and of the two kinds of altered copies, and the actions."""
    rng = np.random.default_rng(0)
    copies = {
        name: gym.make(task, split="eval", **PIXEL_ENV[task]).unwrapped
        for name in ("base", "distractor", "agent")
    }
    if not copies["base"]._distractors:
        raise SystemExit(f"{task} has no distractor: pass models trained on a *-distractor-v0 task")
    out: dict[str, list] = {name: [] for name in (*copies, "actions")}
    for episode in range(episodes):
        for env in copies.values():
            env.reset(seed=700 + episode)
        for mine in copies["distractor"]._distractors:
            mine.state = rng.uniform([-np.pi, -1.0], [np.pi, 1.0])
        copies["distractor"]._pivots = rng.uniform(
            0, copies["base"].image_size - 1, copies["base"]._pivots.shape
        )
        copies["agent"]._pendulum.state = rng.uniform([-np.pi, -1.0], [np.pi, 1.0])
        for step in range(copies["base"]._stack.k + steps):  # the same actions in every copy
            action = rng.uniform(-1.0, 1.0, size=(1,)).astype(np.float32)
            observations = {name: env.step(action)[0] for name, env in copies.items()}
            if step >= copies["base"]._stack.k:  # the stacks hold only frames after the change
                for name, obs in observations.items():
                    out[name].append(obs)
                out["actions"].append(action)
    return {name: np.stack(values) for name, values in out.items()}


def views(model, observations: np.ndarray, actions: np.ndarray) -> dict[str, th.Tensor]:
    with th.no_grad():
        trunk, z = model.policy.trunk_and_embed(th.as_tensor(observations))
        q = model.policy.min_q(model.critic, z, th.as_tensor(actions))
        return {"z": z.float(), "actor input": model.policy.actor_features(trunk, z).float(), "Q": q}


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args()
    th.set_num_threads(1)
    print(
        "| model | distance of phi(s): distractor / agent pairs | angle of phi(s) | distance of the actor's input "
        "| \\|Q difference\\| |"
    )
    print("| --- | --- | --- | --- | --- |")
    data = {}
    for path in args.models:
        task = task_of(path)
        if task not in data:
            data[task] = paired_observations(task, args.episodes, args.steps)
        pairs = data[task]
        model = load_saved_model(path)
        base, moved = views(model, pairs["base"], pairs["actions"]), {}
        for name in ("distractor", "agent"):
            other = views(model, pairs[name], pairs["actions"])
            moved[name] = {
                "distance": (base["z"] - other["z"]).norm(dim=1).mean(),
                "angle": angle(base["z"], other["z"]).mean(),
                "actor": (base["actor input"] - other["actor input"]).norm(dim=1).mean(),
                "Q": (base["Q"] - other["Q"]).abs().mean(),
            }
        cells = [
            f"{float(moved['distractor'][k] / moved['agent'][k]):.2f} "
            f"({float(moved['distractor'][k]):.3g} / {float(moved['agent'][k]):.3g})"
            for k in ("distance", "angle", "actor", "Q")
        ]
        print(
            f"| {path.parent.name} seed {path.stem.removeprefix('seed')} | " + " | ".join(cells) + " |",
            flush=True,
        )


if __name__ == "__main__":
    main()
