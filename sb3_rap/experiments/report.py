"""Tables of a results folder: final returns in the layout of the paper's Table 1, and interquartile
means with stratified-bootstrap confidence intervals (rliable)."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from sb3_rap.experiments.methods import display_name, method_order
from sb3_rap.experiments.results import final_returns, load_evaluations, load_index

REPORT_FILES = ("report.md", "table.md", "table.csv", "final_returns.csv", "iqm.csv", "curves.png", "iqm.png")


def final_table(final: pd.DataFrame) -> pd.DataFrame:
    """:param final: each run's last evaluation, from :func:`~sb3_rap.experiments.results.final_returns`
    :return: one row per task and method: ``mean`` and ``std`` (over runs, ``ddof=0``) of the runs'
        final mean returns, ``runs``, and the ``agent_steps`` / ``env_frames`` of the final evaluation"""
    grouped = final.groupby(["task", "method"])
    table = grouped["mean"].agg(mean="mean", std=lambda x: float(np.std(x)), runs="count")
    table[["agent_steps", "env_frames"]] = grouped[["agent_steps", "env_frames"]].max()
    return table.reset_index()


def table1_layout(table: pd.DataFrame, digits: int = 2) -> pd.DataFrame:
    """:param table: from :func:`final_table`
    :param digits: decimals shown
    :return: the paper's Table 1 layout: a row per task, a column per method, cells ``mean ± std``"""
    cells = table.assign(
        cell=[f"{m:.{digits}f} ± {s:.{digits}f}" for m, s in zip(table["mean"], table["std"])]
    )
    wide = cells.pivot(index="task", columns="method", values="cell").fillna("–")
    wide = wide[method_order(list(wide.columns))]
    wide.columns = [display_name(c) for c in wide.columns]
    wide.index.name = "Task"
    wide.columns.name = None
    return wide


def rliable_modules():
    """:return: rliable's ``library`` and ``metrics``, or an ImportError that says what to install"""
    try:
        from rliable import library, metrics
    except ImportError as exc:
        raise ImportError(
            f"bootstrap intervals need rliable: pip install 'sb3-rap[experiments]' ({exc})"
        ) from exc
    except TypeError as exc:  # arch 7.x (rliable 1.2.0 needs arch < 8) fails to import under pandas 3
        raise ImportError(
            f"rliable's bootstrap package arch does not import ({exc}): rliable 1.2.0 needs arch < 8, "
            f"which needs pandas < 3: pip install pandas==2.3.3 arch==7.2.0"
        ) from exc
    return library, metrics


def bootstrap_intervals(
    scores: dict, func: Callable[..., np.ndarray], reps: int = 2000, seed: int = 0
) -> tuple[dict, dict]:
    """``rliable.library.get_interval_estimates`` (95% stratified bootstrap), reproducible.

    rliable 1.2's ``StratifiedBootstrap`` draws its resamples from numpy's global generator and ignores
    the ``random_state`` it is given, so the same scores gave different intervals from one report to the
    next. The global generator is seeded here and restored after.

    :param scores: method -> (runs x tasks) scores, or a list of such arrays for a ``func`` of several
    :param func: the aggregate, returning a 1-D array
    :param reps: bootstrap resamples
    :param seed: seed of the resamples
    """
    library, _ = rliable_modules()
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():  # arch warns about rliable's RandomState argument
            warnings.simplefilter("ignore", FutureWarning)
            return library.get_interval_estimates(
                scores, func, reps=reps, random_state=np.random.RandomState(seed)
            )
    finally:
        np.random.set_state(state)


def iqm_table(final: pd.DataFrame, reps: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Interquartile mean of the runs' final returns per task and method, with a 95% stratified
    bootstrap confidence interval (``rliable.library.get_interval_estimates`` of
    ``rliable.metrics.aggregate_iqm``). Raw returns are not comparable across tasks, so there is no
    aggregate over tasks.

    :param final: each run's last evaluation
    :param reps: bootstrap resamples
    :param seed: seed of the bootstrap
    :return: one row per task and method: ``iqm``, ``ci_low``, ``ci_high``, ``runs``
    """
    metrics = rliable_modules()[1]
    rows = []
    for task, group in final.groupby("task"):
        scores = {method: g["mean"].to_numpy()[:, None] for method, g in group.groupby("method")}
        points, intervals = bootstrap_intervals(
            scores, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps, seed=seed
        )
        for method, values in scores.items():
            rows.append(
                {
                    "task": task,
                    "method": method,
                    "iqm": float(points[method][0]),
                    "ci_low": float(intervals[method][0, 0]),
                    "ci_high": float(intervals[method][1, 0]),
                    "runs": len(values),
                }
            )
    table = pd.DataFrame(rows, columns=["task", "method", "iqm", "ci_low", "ci_high", "runs"])
    rank = {method: i for i, method in enumerate(method_order(list(table["method"])))}
    return table.sort_values(
        ["task", "method"], key=lambda c: c.map(rank) if c.name == "method" else c, ignore_index=True
    )


def markdown(frame: pd.DataFrame) -> str:
    """:param frame: a table (its index is the first column)
    :return: a GitHub markdown table"""
    frame = frame.reset_index()
    lines = ["| " + " | ".join(map(str, frame.columns)) + " |", "|" + " --- |" * len(frame.columns)]
    lines += [
        "| " + " | ".join(str(v).replace("|", "\\|") for v in row) + " |"
        for row in frame.itertuples(index=False)
    ]
    return "\n".join(lines) + "\n"


def write_report(out: str | Path, reps: int = 2000, seed: int = 0) -> dict[str, Path]:
    """Write the tables and figures of a results folder into ``out/report/``.

    :param out: the results folder
    :param reps: bootstrap resamples of the IQM intervals
    :param seed: seed of the bootstrap
    :return: name -> path of each file written (``REPORT_FILES``)
    :raises ValueError: when no run is done yet
    """
    from sb3_rap.experiments.plots import plot_curves, plot_iqm

    out = Path(out)
    evaluations = load_evaluations(out)
    if evaluations.empty:
        raise ValueError(f"{out}: no finished run with evaluations yet (see {out / 'index.csv'})")
    folder = out / "report"
    folder.mkdir(parents=True, exist_ok=True)
    paths = {name: folder / name for name in REPORT_FILES}
    final = final_returns(evaluations)
    table = final_table(final)
    layout = table1_layout(table)
    iqm = iqm_table(final, reps, seed)
    table.to_csv(paths["final_returns.csv"], index=False)
    layout.to_csv(paths["table.csv"])
    paths["table.md"].write_text(markdown(layout))
    iqm.to_csv(paths["iqm.csv"], index=False)
    plot_curves(evaluations, paths["curves.png"])
    plot_iqm(iqm, paths["iqm.png"])

    index = load_index(out)
    unfinished = index[index["status"] != "done"]
    frames = ", ".join(f"{t}: {int(f)}" for t, f in table.groupby("task")["env_frames"].max().items())
    text = [
        f"# Results of {out.name}\n",
        (
            f"Final evaluation return (mean ± std over runs of each run's last evaluation on the eval split; "
            f"environment frames {frames}):\n"
        ),
        markdown(layout),
        f"\nInterquartile mean of the final returns, 95% stratified bootstrap interval ({reps} resamples):\n",
        markdown(iqm.assign(method=iqm["method"].map(display_name)).set_index("task").round(2)),
        "\n![learning curves](curves.png)\n\n![IQM](iqm.png)\n",
    ]
    if len(unfinished):
        text += [
            "\nRuns not done:\n",
            markdown(unfinished[["run_id", "status", "agent_steps", "error"]].set_index("run_id")),
        ]
    paths["report.md"].write_text("\n".join(text))
    return paths
