"""The algorithms by name: what the command line, rl_zoo3, the configs, the reports and the tests list.

Adding an algorithm is one :func:`register` call (here for the package's own): its rl_zoo3 name, the
paper's name of it, its class and its hyperparameter file.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_rap.algos.dbcsac import DBCSAC
from sb3_rap.algos.drqsac import DrQSAC
from sb3_rap.algos.micosac import MICoSAC
from sb3_rap.algos.pixelsac import PixelSAC
from sb3_rap.algos.rapsac import RAPSAC

# The project's configs: package data (sb3_rap/zoo_configs, also reached as zoo_configs/ in a checkout).
DEFAULT_CONF_DIR = Path(str(resources.files("sb3_rap") / "zoo_configs"))


@dataclass(frozen=True)
class Algorithm:
    """One registered algorithm.

    :param name: rl_zoo3 name, lower case (its ``--algo``), also the runs' label and the config's file name
    :param paper_name: the column name of the paper's Table 1 and its figures
    :param cls: the algorithm's class
    :param config: its hyperparameter file, rl_zoo3's format (``<name>.yml``)
    """

    name: str
    paper_name: str
    cls: type[BaseAlgorithm]
    config: Path


# name -> algorithm, in registration order: the paper's Table 1 order (RAP first).
ALGORITHMS: dict[str, Algorithm] = {}


def register(
    name: str, paper_name: str, cls: type[BaseAlgorithm], config: str | Path | None = None
) -> Algorithm:
    """Make an algorithm known to the command line, rl_zoo3, the configs and the reports.

    :param name: rl_zoo3 name, lower case
    :param paper_name: the name tables and plots show
    :param cls: the algorithm's class
    :param config: its ``<name>.yml`` (default: the project's ``zoo_configs/<name>.yml``)
    :return: the registered entry
    :raises ValueError: for a name registered already or a config file not named ``<name>.yml``
    """
    if name in ALGORITHMS:
        raise ValueError(f"algorithm {name!r} is registered already")
    path = Path(config) if config is not None else DEFAULT_CONF_DIR / f"{name}.yml"
    if path.name != f"{name}.yml":
        raise ValueError(f"{path}: the config of {name!r} must be named {name}.yml")
    ALGORITHMS[name] = Algorithm(name, paper_name, cls, path)
    return ALGORITHMS[name]


def algorithm(name: str) -> Algorithm:
    """A registered algorithm by name.

    :param name: an algorithm name, e.g. ``"rapsac"``
    :return: its entry
    :raises ValueError: naming the known algorithms"""
    try:
        return ALGORITHMS[name]
    except KeyError:
        raise ValueError(f"unknown algorithm {name!r}; choose from {', '.join(ALGORITHMS)}") from None


register("rapsac", "RAP", RAPSAC)
register("pixelsac", "SAC", PixelSAC)
register("micosac", "MICo", MICoSAC)
register("dbcsac", "DBC", DBCSAC)
register("drqsac", "DrQ", DrQSAC)
