"""Probe: does a trained pixel model's embedding ignore what the agent does not control?

The paper's claim for a behavioural metric is that states which differ only in what neither the
rewards nor the dynamics of the agent depend on are embedded close together. This probe builds such
pairs on a pixel Pendulum's held-out footage: copies of one episode (same seed: same footage, same
agent, same actions) in which the second copy changes one thing:

- *background pairs*: the background plays another clip of the held-out footage, at a random frame;
- *distractor pairs* (a ``*-distractor-v0`` task only): the distractors get another angle, velocity and
  pivot;
- *agent pairs*, the yardstick: the agent's own pendulum gets another angle and velocity.

For each model and each kind of pair but the yardstick it prints, over the pairs of ``--episodes``
episodes of ``--steps`` random actions:

- the mean Euclidean distance of the embeddings phi(s) over those pairs, relative to agent pairs;
- the same for the angle between the embeddings, for the actor's input (its head over the trunk) and for
  the actor's deterministic action tanh(mu(s)), what the policy does;
- the mean |Q(s, a) - Q(s', a)| of the critic (clipped double Q, at the action taken), relative to
  agent pairs;
- the same distance for the critic's greedy action argmax_a Q(s, a), over ``GREEDY_GRID`` actions: the
  action that the actor, trained to raise Q, is drawn to (docs/learning.md section 1bb); and for its soft
  action, the mean of exp(Q(s, a) / alpha) over the same grid, which an argmax's jumps where Q is flat
  do not move.

A ratio of 0 is an embedding (or critic) blind to the change, 1 one that moves as much for it as for
the agent's own state (docs/learning.md sections 1o and 1az). The task is read from each model's path;
``--out`` also writes the ratios as JSON, ``--figure`` plots them per method.

    python benchmarks/probe_distractor_invariance.py \
        results/bench_learning/distractor/runs/PixelPendulum-natural-distractor-v0/*/seed0.zip
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th

import sb3_rap.envs  # noqa: F401  (registers the ids)
from bench_learning import PIXEL_ENV, load_saved_model, method_folder, saved_models_parser, task_of
from sb3_rap.envs.backgrounds import NaturalVideo
from sb3_rap.nn.distances import angle


def other_clip(video: NaturalVideo, shown: str, rng: np.random.Generator) -> None:
    """Switch ``video`` to a random clip other than ``shown``, at a random frame (the clip then plays on
    without drawing from the env's distraction stream, so the copies' streams stay equal)."""
    others = [clip for clip in video.footage if clip[0] != shown]
    if not others:
        raise SystemExit("the held-out footage has one clip: background pairs need two")
    _, video._frames = others[rng.integers(len(others))]
    video._t = int(rng.integers(len(video._frames)))


def paired_observations(task: str, episodes: int, steps: int) -> dict[str, np.ndarray]:
    """The observations of the base copies and of each kind of altered copy, and the actions."""
    rng = np.random.default_rng(0)
    clips = np.random.default_rng(1)  # its own stream: the distractor and agent pairs of section 1o stay
    base = gym.make(task, split="eval", **PIXEL_ENV[task]).unwrapped
    if not isinstance(base._background, NaturalVideo):
        raise SystemExit(f"{task} has no natural-video background: pass models trained on a *-natural* task")
    kinds = ("background", "distractor", "agent") if base._distractors else ("background", "agent")
    copies = {"base": base} | {
        name: gym.make(task, split="eval", **PIXEL_ENV[task]).unwrapped for name in kinds
    }
    out: dict[str, list] = {name: [] for name in (*copies, "actions")}
    for episode in range(episodes):
        for env in copies.values():
            env.reset(seed=700 + episode)
        if "distractor" in copies:
            for mine in copies["distractor"]._distractors:
                mine.state = rng.uniform([-np.pi, -1.0], [np.pi, 1.0])
            copies["distractor"]._pivots = rng.uniform(0, base.image_size - 1, base._pivots.shape)
        copies["agent"]._pendulum.state = rng.uniform([-np.pi, -1.0], [np.pi, 1.0])
        other_clip(copies["background"]._background, base._background_name, clips)
        for step in range(base._stack.k + steps):  # the same actions in every copy
            action = rng.uniform(-1.0, 1.0, size=(1,)).astype(np.float32)
            observations = {name: env.step(action)[0] for name, env in copies.items()}
            if step >= base._stack.k:  # the stacks hold only frames after the change
                for name, obs in observations.items():
                    out[name].append(obs)
                out["actions"].append(action)
    return {name: np.stack(values) for name, values in out.items()}


GREEDY_GRID = th.linspace(-1.0, 1.0, 201)  # the 1-D action of the pixel Pendulum, in steps of 0.01


def critic_actions(model, z: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """The critic's greedy action argmax_a Q(s, a) over ``GREEDY_GRID`` and its soft action, the mean action
    of exp(Q(s, a) / alpha) over the grid: the policy that SAC's actor loss projects onto (the clipped
    double Q; (B, 1) each)."""
    if model.action_space.shape != (1,):
        raise SystemExit(
            f"the critic's actions are found on a 1-D grid; this model's action has shape {model.action_space.shape}"
        )
    grid = GREEDY_GRID.to(z.device)
    q = model.policy.min_q(
        model.critic, z.repeat_interleave(len(grid), dim=0), grid.repeat(len(z)).unsqueeze(1).to(z.dtype)
    )
    q = q.view(len(z), len(grid)).float()
    soft = th.softmax(q / model.entropy_coefficient().float(), dim=1) @ grid
    return grid[q.argmax(dim=1)].unsqueeze(1), soft.unsqueeze(1)


def views(model, observations: np.ndarray, actions: np.ndarray) -> dict[str, th.Tensor]:
    with th.no_grad():
        trunk, z = model.policy.trunk_and_embed(th.as_tensor(observations))
        q = model.policy.min_q(model.critic, z, th.as_tensor(actions))
        actor_input = model.policy.actor_features(trunk, z)
        action = th.tanh(model.policy.actor.dist_params_from_features(actor_input)[0].float())
        greedy, soft = critic_actions(model, z)
        return {
            "z": z.float(),
            "actor input": actor_input.float(),
            "action": action,
            "Q": q,
            "greedy": greedy,
            "soft": soft,
        }


def moves(base: dict[str, th.Tensor], other: dict[str, th.Tensor]) -> dict[str, float]:
    """How far each view moves from the base copies to the altered ones, averaged over the pairs."""

    def distance(view: str) -> float:
        return float((base[view] - other[view]).norm(dim=1).mean())

    return {
        "distance": distance("z"),
        "angle": float(angle(base["z"], other["z"]).mean()),
        "actor": distance("actor input"),
        "action": distance("action"),
        "Q": float((base["Q"] - other["Q"]).abs().mean()),
        "greedy": distance("greedy"),
        "soft": distance("soft"),
    }


MARKERS = {  # the ratios that the figure draws: each one's label and scatter style
    "distance": ("distance of phi(s)", dict(color="C0", s=18)),
    "action": ("distance of the action", dict(color="C2", marker="x", s=18)),
    "Q": ("|Q difference|", dict(facecolors="none", edgecolors="C3", s=18)),
    "greedy": ("critic's greedy action", dict(color="C1", marker="^", s=14)),
}


def plot_ratios(records: list[dict], path: Path) -> Path:
    """One panel per task and kind of pair: each method's ratios over its seeds, phi(s)'s distance as
    filled dots, the actor's action as crosses, the critic's |Q difference| as open dots and its greedy
    action as triangles."""
    import matplotlib.pyplot as plt

    from sb3_rap.experiments.methods import display_name, method_order
    from sb3_rap.experiments.plots import save_figure

    panels = sorted({(r["task"], r["pairs"]) for r in records})
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
    for ax, (task, kind) in zip(axes[0], panels):
        mine = [r for r in records if (r["task"], r["pairs"]) == (task, kind)]
        methods = method_order(sorted({r["method"] for r in mine}))
        for x, method in enumerate(methods):
            ratios = [r["ratios"] for r in mine if r["method"] == method]
            jitter = np.linspace(-0.12, 0.12, len(ratios))
            for key, (_, style) in MARKERS.items():
                ax.scatter(x + jitter, [r[key] for r in ratios], **style)
        ax.set_xticks(range(len(methods)), [display_name(m) for m in methods], rotation=30, ha="right")
        highest = max(r["ratios"][k] for r in mine for k in MARKERS)
        # room above the dots for the legend
        ax.set(title=f"{task}\n{kind} pairs / agent pairs", ylim=(0, max(1.0, 1.45 * highest)))
        ax.set_ylabel("ratio (0: blind to it)")
        ax.grid(axis="y", alpha=0.3)
    for label, style in MARKERS.values():
        axes[0, 0].scatter([], [], label=label, **style)
    axes[0, 0].legend(fontsize=8, loc="upper left", ncol=2)
    return save_figure(fig, path, dpi=100)


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument(
        "--out", type=Path, help="also write the ratios here (JSON, one record a model and kind)"
    )
    parser.add_argument("--figure", type=Path, help="also plot the ratios per method here (PNG)")
    args = parser.parse_args()
    th.set_num_threads(1)
    print(
        "| model | pairs | distance of phi(s): these / agent pairs | angle of phi(s) | distance of the actor's input "
        "| distance of its action | \\|Q difference\\| | distance of the critic's greedy action | its soft action |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    data, records = {}, []
    for path in args.models:
        task = task_of(path)
        if task not in data:
            data[task] = paired_observations(task, args.episodes, args.steps)
        pairs = data[task]
        model = load_saved_model(path)
        base = views(model, pairs["base"], pairs["actions"])
        moved = {
            name: moves(base, views(model, pairs[name], pairs["actions"]))
            for name in pairs
            if name not in ("base", "actions")
        }
        method = method_folder(path).name
        for kind in (name for name in moved if name != "agent"):
            ratios = {k: moved[kind][k] / moved["agent"][k] for k in moved[kind]}
            cells = [f"{ratios[k]:.2f} ({moved[kind][k]:.3g} / {moved['agent'][k]:.3g})" for k in ratios]
            print(
                f"| {method} seed {path.stem.removeprefix('seed')} | {kind} | " + " | ".join(cells) + " |",
                flush=True,
            )
            records.append(
                {"model": str(path), "task": task, "method": method, "seed": path.stem}
                | {"pairs": kind, "ratios": ratios, "moves": moved[kind], "agent": moved["agent"]}
            )
    if args.out:
        args.out.write_text(json.dumps(records, indent=1))
    if args.figure:
        print(f"figure: {plot_ratios(records, args.figure)}")


if __name__ == "__main__":
    main()
