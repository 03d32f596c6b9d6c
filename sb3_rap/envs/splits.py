"""The train/eval split of distractions: disjoint footage, distinct random streams."""

from __future__ import annotations

import numpy as np

SPLITS = ("train", "eval")


def check_split(split: str) -> int:
    """Validate a split name.

    :param split: ``"train"`` or ``"eval"``
    :return: its index in :data:`SPLITS`
    """
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    return SPLITS.index(split)


def distraction_rng(seed: int, split: str) -> np.random.Generator:
    """A random stream for distractions; the same seed gives different streams for train and eval.

    :param seed: seed drawn from the env's ``np_random`` at a seeded reset
    :param split: ``"train"`` or ``"eval"``
    :return: the generator
    """
    return np.random.default_rng([seed, check_split(split)])
