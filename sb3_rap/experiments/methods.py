"""How tables and plots name and order the registered algorithms (:mod:`sb3_rap.algos.registry`)."""

from __future__ import annotations

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_rap.algos.registry import ALGORITHMS, algorithm


def method_class(name: str) -> type[BaseAlgorithm]:
    """:param name: an algorithm name, e.g. ``"rapsac"``
    :return: its class
    :raises ValueError: naming the known algorithms"""
    return algorithm(name).cls


def display_name(label: str) -> str:
    """:param label: a run label, ``<algo>`` or ``<algo>+<key>=<value>...`` for a sweep variant
    :return: the paper's name of the algorithm with the variant kept, e.g. ``RAP+rap_coef=0.1``"""
    algo, plus, variant = label.partition("+")
    entry = ALGORITHMS.get(algo)
    return (entry.paper_name if entry else algo) + plus + variant


def method_order(labels: list[str]) -> list[str]:
    """:param labels: run labels
    :return: the labels in registration order (Table 1's) of their algorithm, then by label"""
    rank = {name: i for i, name in enumerate(ALGORITHMS)}
    return sorted(set(labels), key=lambda label: (rank.get(label.partition("+")[0], len(rank)), label))
