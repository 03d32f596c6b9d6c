"""Probe: how far does phi(s) of fixed states move between the checkpoints of one run?

Reads the models a ``bench_learning.py pixels --trace`` run saved at its evaluations
(``seed<k>_trace/step<n>.zip``), embeds the reference model's held-out states (the first half of 5 of
probe_critic's episodes) with each, and prints, between consecutive checkpoints, the mean relative move
``||phi_b(s) - phi_a(s)|| / ||phi_a(s)||`` and the mean cosine between ``phi_a(s)`` and ``phi_b(s)``. A
critic reads phi(s) as its input: a larger move is a faster-moving input (docs/learning.md section 1w).

    python benchmarks/probe_embedding_drift.py <.../rapsac/seed15_trace ...> --reference <seed13.zip>
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import torch as th

from bench_learning import embed, load_saved_model, saved_models_parser, task_of
from probe_critic import reference_episodes


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--reference", type=Path, required=True, help="a seed<k>.zip that learned")
    args = parser.parse_args()
    th.set_num_threads(1)
    observations = reference_episodes(load_saved_model(args.reference), task_of(args.reference), 5)[0]
    for folder in args.models:
        checkpoints = sorted(folder.glob("step*.zip"), key=lambda p: int(p.stem[4:]))
        embeddings = [embed(load_saved_model(path), observations) for path in checkpoints]
        moves = []
        for (a, b), path in zip(pairwise(embeddings), checkpoints[1:]):
            move = ((b - a).norm(dim=1) / a.norm(dim=1)).mean().item()
            cosine = th.nn.functional.cosine_similarity(a, b, dim=1).mean().item()
            moves.append(f"to {path.stem}: {move:.2f} (cos {cosine:.2f})")
        print(f"{folder}: " + ", ".join(moves))


if __name__ == "__main__":
    main()
