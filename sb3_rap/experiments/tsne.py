"""t-SNE of the learned latent space (paper App. E, Fig. 12-13): observations of the evaluation split
embedded by each model's encoder, coloured by the background video and by the predicted Q-value."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import torch as th

from sb3_rap.experiments.layout import run_folder
from sb3_rap.experiments.methods import display_name, method_class
from sb3_rap.experiments.plots import save_figure
from sb3_rap.experiments.run_config import read_spec
from sb3_rap.experiments.run_env import make_env

# Observations encoded per forward pass.
ENCODE_BATCH = 256
# Below this largest per-dimension std the embeddings are one point: there is nothing to map (and
# scikit-learn's PCA initialisation would divide by zero).
COLLAPSED_STD = 1e-4


@dataclass
class Latents:
    """What a model makes of a set of observations.

    :param embeddings: encoder outputs phi(s), (N, n)
    :param q_values: min over the Q-networks at the policy's deterministic action, (N,)
    :param backgrounds: ``info["background"]`` of each observation (the footage shown)
    """

    embeddings: np.ndarray
    q_values: np.ndarray
    backgrounds: list[str]


def rollout(model, env: gym.Env, episodes: int, seed: int = 0) -> tuple[np.ndarray, list[str]]:
    """:param model: a trained model
    :param env: the env (its ``info["background"]`` names the footage; "none" when it has no such key)
    :param episodes: episodes to play with the deterministic policy
    :param seed: seed of the first reset
    :return: the observations seen (N, ...) and the background of each"""
    observations, backgrounds = [], []
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode)
        done = False
        while not done:
            observations.append(obs)
            backgrounds.append(str(info.get("background", "none")))
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
    return np.stack(observations), backgrounds


def encode(model, observations: np.ndarray, backgrounds: list[str]) -> Latents:
    """:param model: a :class:`~sb3_rap.algos.MetricSAC`
    :param observations: (N, ...) observations
    :param backgrounds: their backgrounds
    :return: embeddings and predicted Q-values"""
    policy = model.policy
    embeddings, q_values = [], []
    with th.no_grad():
        for start in range(0, len(observations), ENCODE_BATCH):
            obs, _ = policy.obs_to_tensor(observations[start : start + ENCODE_BATCH])
            z = policy.embed(obs)
            actions = policy.actor(obs, deterministic=True)
            q_values.append(policy.min_q(policy.critic, z, actions).reshape(-1).cpu().numpy())
            embeddings.append(z.float().cpu().numpy())
    return Latents(np.concatenate(embeddings), np.concatenate(q_values), backgrounds)


def tsne(embeddings: np.ndarray, seed: int = 0, perplexity: float = 30.0) -> np.ndarray | None:
    """:param embeddings: (N, n) with N >= 4
    :param seed: seed of t-SNE
    :param perplexity: t-SNE perplexity (capped at (N - 1) / 3 for small N)
    :return: (N, 2) scikit-learn t-SNE coordinates, or None when the embeddings are one point (the
        encoder has collapsed: largest per-dimension std below ``COLLAPSED_STD``)"""
    from sklearn.manifold import TSNE

    if len(embeddings) < 4:
        raise ValueError(f"t-SNE needs at least 4 observations, got {len(embeddings)}: play more episodes")
    if embeddings.std(0).max() < COLLAPSED_STD:
        return None
    perplexity = min(perplexity, (len(embeddings) - 1) / 3)
    return TSNE(n_components=2, perplexity=perplexity, init="pca", random_state=seed).fit_transform(
        embeddings
    )


def plot_tsne(panels: dict[str, tuple[np.ndarray | None, Latents]], path: str | Path, dpi: int = 110) -> Path:
    """Top row: points coloured by background video (Fig. 12); bottom row: by predicted Q, darker is
    higher (Fig. 13); one column per model (a collapsed encoder's column says so).

    :param panels: title -> (t-SNE coordinates or None for collapsed embeddings, latents)
    :param path: PNG file
    :param dpi: resolution
    :return: ``path``
    """
    names = sorted({b for _, latents in panels.values() for b in latents.backgrounds})
    # the colours of the tab10 (tab20) colormap
    colors = dict(zip(names, matplotlib.color_sequences["tab10" if len(names) <= 10 else "tab20"]))
    fig, axes = plt.subplots(2, len(panels), figsize=(4.2 * len(panels) + 1.6, 7.6), squeeze=False)
    for column, (title, (xy, latents)) in enumerate(panels.items()):
        top, bottom = axes[0, column], axes[1, column]
        top.set_title(f"{title}: background video", fontsize=10)
        bottom.set_title(f"{title}: predicted Q", fontsize=10)
        for ax in (top, bottom):
            ax.set_xticks([])
            ax.set_yticks([])
        if xy is None:
            spread = latents.embeddings.std(0).max()
            for ax in (top, bottom):
                ax.text(
                    0.5,
                    0.5,
                    f"all {len(latents.backgrounds)} embeddings equal\n(largest std {spread:.1e}):\n"
                    "the encoder has collapsed",
                    ha="center",
                    va="center",
                    transform=ax.transAxes,
                )
            continue
        for name in names:
            mask = np.array([b == name for b in latents.backgrounds])
            if mask.any():
                top.scatter(xy[mask, 0], xy[mask, 1], s=9, color=colors[name], label=name)
        points = bottom.scatter(xy[:, 0], xy[:, 1], s=9, c=latents.q_values, cmap="Blues")
        fig.colorbar(points, ax=bottom, fraction=0.046, pad=0.02)
    handles = [plt.Line2D([], [], marker="o", linestyle="", color=colors[name], label=name) for name in names]
    axes[0, -1].legend(
        handles=handles,
        title="background",
        fontsize=8,
        title_fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        markerscale=2,
    )
    return save_figure(fig, path, dpi)


def tsne_from_results(
    out: str | Path,
    task: str,
    methods: Sequence[str],
    seed: int = 0,
    episodes: int = 4,
    model: str = "final",
    path: str | Path | None = None,
) -> Path:
    """t-SNE figure of the runs ``methods`` x ``task`` x ``seed`` of a results folder, each model playing
    ``episodes`` episodes of the evaluation split of its own env settings.

    :param out: the results folder
    :param task: env id
    :param methods: run labels, e.g. ``["rapsac", "micosac", "dbcsac"]``
    :param seed: the runs' seed (also seeds the episodes and t-SNE)
    :param episodes: episodes per model
    :param model: ``"final"`` or ``"best"`` model of each run
    :param path: PNG file (default ``out/report/tsne_<task>_seed<seed>.png``)
    :return: the path written
    :raises FileNotFoundError: naming a run without that model
    """
    if model not in ("final", "best"):
        raise ValueError(f"model must be 'final' or 'best', got {model!r}")
    path = Path(path) if path is not None else Path(out) / "report" / f"tsne_{task}_seed{seed}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    panels = {}
    for method in methods:
        folder = run_folder(out, method, task, seed)
        zip_path = folder.final_model if model == "final" else folder.best_model
        if not zip_path.is_file():
            raise FileNotFoundError(
                f"{zip_path}: no {model} model for {method} / {task} / seed {seed} "
                f"(see {Path(out) / 'index.csv'})"
            )
        spec = read_spec(folder)
        agent = method_class(spec.algo).load(zip_path, device="cpu", custom_objects={"buffer_size": 1})
        env = make_env(spec, "eval")
        try:
            observations, backgrounds = rollout(agent, env, episodes, seed)
        finally:
            env.close()
        latents = encode(agent, observations, backgrounds)
        panels[display_name(method)] = (tsne(latents.embeddings, seed), latents)
    return plot_tsne(panels, path)
