"""Figures of a results folder: learning curves against environment frames (the paper's Fig. 3-4 axes)
and the interquartile means with their intervals."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import matplotlib.pyplot as plt
import pandas as pd

from sb3_rap.experiments.methods import display_name, method_order

if TYPE_CHECKING:
    from matplotlib.typing import ColorType


def plot_curves(evaluations: pd.DataFrame, path: str | Path, dpi: int = 110) -> Path:
    """One panel per task: for each method the mean evaluation return over runs against environment
    frames, shaded +- one standard deviation over runs.

    :param evaluations: from :func:`~sb3_rap.experiments.results.load_evaluations`
    :param path: PNG file
    :param dpi: resolution
    :return: ``path``
    """
    tasks, methods, colors = _panels(evaluations)
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.6 * len(tasks), 3.6), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        for method in methods:
            runs = evaluations[(evaluations["task"] == task) & (evaluations["method"] == method)]
            if runs.empty:
                continue
            stats = runs.groupby("env_frames")["mean"].agg(["mean", "std", "count"]).fillna(0.0)
            x = stats.index.to_numpy()
            n = runs["seed"].nunique()
            label = f"{display_name(method)} ({n} run{'s' if n > 1 else ''})"
            ax.plot(x, stats["mean"], marker="o", markersize=3, color=colors[method], label=label)
            ax.fill_between(
                x,
                stats["mean"] - stats["std"],
                stats["mean"] + stats["std"],
                color=colors[method],
                alpha=0.2,
                linewidth=0,
            )
        ax.set_title(task, fontsize=10)
        ax.set_xlabel("environment frames")
        ax.set_ylabel("evaluation return")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    return save_figure(fig, path, dpi)


def plot_iqm(iqm: pd.DataFrame, path: str | Path, dpi: int = 110) -> Path:
    """One panel per task: each method's IQM of final returns (dot) with its 95% bootstrap interval (bar).

    :param iqm: from :func:`~sb3_rap.experiments.report.iqm_table`
    :param path: PNG file
    :param dpi: resolution
    :return: ``path``
    """
    tasks, methods, colors = _panels(iqm)
    names = [display_name(m) for m in reversed(methods)]
    width = 4.0 * len(tasks) + 0.08 * max(map(len, names))  # room for the method names
    fig, axes = plt.subplots(
        1, len(tasks), figsize=(width, 1.0 + 0.45 * len(methods)), sharey=True, squeeze=False
    )
    for ax, task in zip(axes[0], tasks):
        rows = iqm[iqm["task"] == task].set_index("method")
        for y, method in enumerate(reversed(methods)):
            if method not in rows.index:
                continue
            row = rows.loc[method]
            ax.errorbar(
                row["iqm"],
                y,
                xerr=[[row["iqm"] - row["ci_low"]], [row["ci_high"] - row["iqm"]]],
                fmt="o",
                color=colors[method],
                capsize=4,
                linewidth=2,
            )
        ax.set_yticks(range(len(methods)), names)
        ax.set_ylim(-0.6, len(methods) - 0.4)
        ax.set_title(task, fontsize=10)
        ax.set_xlabel("IQM of final return (95% CI)")
        ax.grid(axis="x", alpha=0.3)
    return save_figure(fig, path, dpi)


def _panels(frame: pd.DataFrame) -> tuple[list[str], list[str], dict[str, ColorType]]:
    """The tasks (one panel each), the methods in Table 1's order, and one colour per method."""
    methods = method_order(list(frame["method"].unique()))
    tab10 = matplotlib.color_sequences["tab10"]  # the colours of the tab10 colormap
    return sorted(frame["task"].unique()), methods, dict(zip(methods, tab10))


def save_figure(fig: plt.Figure, path: str | Path, dpi: int) -> Path:
    """Lay out, write as PNG and close a figure.

    :param fig: the figure
    :param path: PNG file
    :param dpi: resolution
    :return: ``path``
    """
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return Path(path)
