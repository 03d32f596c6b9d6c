"""The algorithms a config or a command line names, and how tables and plots label them."""

from __future__ import annotations

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_rap.algos import DBCSAC, RAPSAC, DrQSAC, MICoSAC, PixelSAC

# rl_zoo3 names (lower case, as its --algo); the order is the paper's Table 1 (RAP first).
METHODS: dict[str, type[BaseAlgorithm]] = {
    "rapsac": RAPSAC,
    "pixelsac": PixelSAC,
    "micosac": MICoSAC,
    "dbcsac": DBCSAC,
    "drqsac": DrQSAC,
}

# Column names of the paper's Table 1 and its figures.
PAPER_NAMES = {"rapsac": "RAP", "pixelsac": "SAC", "micosac": "MICo", "dbcsac": "DBC", "drqsac": "DrQ"}


def method_class(name: str) -> type[BaseAlgorithm]:
    """:param name: an algorithm name, e.g. ``"rapsac"``
    :return: its class
    :raises ValueError: naming the known algorithms"""
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"unknown algorithm {name!r}; choose from {', '.join(METHODS)}") from None


def display_name(label: str) -> str:
    """:param label: a run label, ``<algo>`` or ``<algo>+<key>=<value>...`` for a sweep variant
    :return: the paper's name of the algorithm with the variant kept, e.g. ``RAP+rap_coef=0.1``"""
    algo, plus, variant = label.partition("+")
    return PAPER_NAMES.get(algo, algo) + plus + variant


def method_order(labels: list[str]) -> list[str]:
    """:param labels: run labels
    :return: the labels in Table 1's order of their algorithm, then by label"""
    rank = {name: i for i, name in enumerate(METHODS)}
    return sorted(set(labels), key=lambda label: (rank.get(label.partition("+")[0], len(rank)), label))
