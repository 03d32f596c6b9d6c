"""Probe: how much of a pixel model's embedding spread each part of the pendulum's state takes.

Loads models a ``bench_learning.py pixels`` grid saved (``seed<k>.zip``, or ``--trace`` checkpoints), embeds
the observations of probe_state_decoding's 16 held-out episodes, played by a reference model (``--reference``,
half of them with random actions; the same for every model), and, for each group of state variables (the
pendulum's angle as ``cos, sin``; its velocity as ``theta_dot`` and ``theta_dot`` times ``cos`` and ``sin``; on a
task with distractors, each distractor's ``cos, sin, theta_dot``), fits an affine least-squares map from the group
to z and prints the fraction of z's total variance (the trace of its covariance) that the fit explains. Unlike the R^2 of decoding, which a
rescaling of a direction leaves unchanged, this fraction shows a metric that stretches the embedding along
one part of the state and squeezes it along another (docs/learning.md section 1ah).

    python benchmarks/probe_state_stretch.py <.../rapsac/seed58_trace/step2000.zip ...> --reference <seed61.zip>
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch as th

from bench_learning import embed, load_saved_model, saved_models_parser, task_of
from probe_state_decoding import observations_and_states


def explained_fraction(z: np.ndarray, states: np.ndarray) -> float:
    """The fraction of ``trace(cov z)`` explained by an affine least-squares map from ``states``."""
    z = z - z.mean(0)
    design = np.column_stack([states, np.ones(len(states))])
    fitted = design @ np.linalg.lstsq(design, z, rcond=None)[0]
    return float((fitted**2).sum() / (z**2).sum())


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--reference", type=Path, required=True, help="the model that plays the episodes")
    args = parser.parse_args()
    th.set_num_threads(1)
    th.manual_seed(0)  # the reference's stochastic episodes: the same states on every call
    observations, states = observations_and_states(load_saved_model(args.reference), task_of(args.reference))
    angle = states[:, :2]
    velocity = states[:, [2]] * np.column_stack([np.ones(len(states)), angle])
    distractors = [states[:, i : i + 3] for i in range(3, states.shape[1], 3)]
    print("| model | angle | velocity | each distractor's state |")
    print("| --- | --- | --- | --- |")
    for path in args.models:
        z = embed(load_saved_model(path), observations).numpy()
        shares = [explained_fraction(z, part) for part in (angle, velocity, *distractors)]
        name = f"{path.parent.parent.name} {path.parent.name} {path.stem}"
        print(
            f"| {name} | {shares[0]:.3f} | {shares[1]:.3f} | {', '.join(f'{d:.3f}' for d in shares[2:])} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
