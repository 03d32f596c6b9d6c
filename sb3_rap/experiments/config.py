"""Hyperparameter files ``zoo_configs/<algo>.yml`` (rl_zoo3's format), read as data and checked.

A file maps registered env ids to sections; top-level keys that start with ``_`` hold YAML anchors
(templates) and are not env ids. A section holds rl_zoo3's ``n_timesteps``, ``policy`` and
``env_kwargs``, and keyword arguments of the algorithm (``policy_kwargs`` included). Everything is
checked against the constructors that will receive it: the algorithm, the policy, the encoder and
the env, keys and types (:mod:`sb3_rap.experiments.validation`), then values with the constructors' own
rules (:mod:`sb3_rap.validation`). Nothing is evaluated: ``yaml.safe_load`` only.
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml
from gymnasium.envs.registration import load_env_creator

from sb3_rap.algos.registry import ALGORITHMS, algorithm
from sb3_rap.experiments.methods import method_class
from sb3_rap.experiments.validation import ConfigError, Param, check_kwargs, parameters
from sb3_rap.validation import Instance, Int, check_arguments, check_policy_kwargs, rules_of

# Section keys that rl_zoo3 reads itself; the rest go to the algorithm's constructor.
ZOO_PARAMS = {
    "n_timesteps": Param(int, inspect.Parameter.empty),
    "policy": Param(str, "CnnPolicy"),
    "env_kwargs": Param(dict[str, Any], None),
}
_BY_NAME = "rl_zoo3 imports or evaluates it by name; sb3-rap configs are data only"
# rl_zoo3 keys that must not appear, and keyword arguments given per run rather than per file.
SECTION_RESERVED = {
    "frame_stack": "the envs stack frames themselves (env_kwargs frame_stack); rl_zoo3's VecFrameStack "
    "would stack the stacks again",
    "normalize": "observations are uint8 images that the policy scales; VecNormalize would make them floats",
    "n_envs": "a config describes one env (the paper's setting); for rl_zoo3 give --hyperparams n_envs:N",
    "env_wrapper": _BY_NAME,
    "vec_env_wrapper": _BY_NAME,
    "callback": _BY_NAME,
    "monitor_kwargs": _BY_NAME,
    "noise_type": _BY_NAME,
    "noise_std": _BY_NAME,
    "env": "the env is the section's id",
    "seed": "set per run (sb3-rap run --seeds, rl_zoo3 --seed)",
    "verbose": "set per run (rl_zoo3 --verbose)",
    "device": "set per run (--device)",
    "tensorboard_log": "set per run (rl_zoo3 -tb); sb3-rap runs log into their results folder",
    "_init_setup_model": "internal to Stable-Baselines3",
}
ENV_RESERVED = {"split": "chosen per use: 'train' for training, 'eval' for the evaluation env"}
POLICY_RESERVED = {
    "observation_space": "taken from the env",
    "action_space": "taken from the env",
    "lr_schedule": "made from learning_rate",
    "share_features_extractor": "fixed by MetricSACPolicy (the critic trains the encoder, the actor "
    "sees detached features)",
}
EXTRACTOR_RESERVED = {"observation_space": "taken from the env"}
ZOO_RULES = {"n_timesteps": Int(1), "policy": Instance(str, "a policy alias")}


def config_path(algo: str, conf_dir: str | Path | None = None) -> Path:
    """:param algo: algorithm name, e.g. ``"rapsac"``
    :param conf_dir: folder of ``<algo>.yml`` files (default: the file the algorithm is registered with)
    :return: the path of the algorithm's config file"""
    config = algorithm(algo).config
    return config if conf_dir is None else Path(conf_dir) / config.name


def read_yaml(path: str | Path) -> Any:
    """:param path: a YAML file
    :return: its content, read with ``yaml.safe_load``
    :raises ConfigError: when the file is missing or not valid YAML"""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such config file (the project's are zoo_configs/<algo>.yml)")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc


def load_config(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a config file and check its layout (sections are mappings keyed by registered env ids).

    :param path: the file
    :return: env id -> section (templates left out)
    :raises ConfigError: naming the file and the key
    """
    import sb3_rap.envs  # noqa: F401  (registers the ids)

    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(
            f"{path}: expected a mapping of env ids to hyperparameters, got {type(data).__name__}"
        )
    sections = {}
    for key, section in data.items():
        if str(key).startswith("_"):
            continue
        if key not in gym.registry:
            close = [i for i in gym.registry if i.lower().startswith(str(key).lower()[:8])][:3]
            raise ConfigError(
                f"{path}: {key!r} is not a registered env id (similar: {', '.join(close) or 'none'}). "
                f"Top-level keys starting with '_' are templates for YAML anchors."
            )
        if not isinstance(section, dict):
            raise ConfigError(
                f"{path}: {key}: expected a mapping of hyperparameters, got {type(section).__name__}"
            )
        sections[key] = section
    return sections


def check_section(
    algo: str, env_id: str, section: Mapping[str, Any], where: str, policy: str | None = None
) -> dict:
    """Check one section (or overrides of one) against the algorithm, its policy, encoder and env.

    :param algo: algorithm name
    :param env_id: registered env id
    :param section: the hyperparameters
    :param where: file and key path, for error messages
    :param policy: the policy alias when ``section`` does not name it (default ``"CnnPolicy"``)
    :return: the checked section (lists made tuples where only tuples fit)
    :raises ConfigError: naming the key and ``where``
    """
    cls = method_class(algo)
    checked = check_kwargs({**parameters(cls), **ZOO_PARAMS}, section, where, cls.__name__, SECTION_RESERVED)
    check_arguments(where, {**rules_of(cls), **ZOO_RULES}, checked, ConfigError)
    policy = checked.get("policy", policy or "CnnPolicy")
    if policy not in cls.policy_aliases:
        raise ConfigError(f"{where}: policy {policy!r}: choose from {', '.join(cls.policy_aliases)}")
    if checked.get("env_kwargs") is not None:
        checked["env_kwargs"] = check_env_kwargs(env_id, checked["env_kwargs"], f"{where}.env_kwargs")
    if checked.get("policy_kwargs") is not None:
        checked["policy_kwargs"] = _check_policy_kwargs(
            cls.policy_aliases[policy], checked["policy_kwargs"], f"{where}.policy_kwargs"
        )
    return checked


def check_env_kwargs(env_id: str, kwargs: Mapping[str, Any], where: str) -> dict[str, Any]:
    """:param env_id: registered env id
    :param kwargs: keyword arguments for ``gym.make(env_id, **kwargs)``
    :param where: file and key path, for error messages
    :return: the checked keyword arguments
    :raises ConfigError: for a key the env does not take, one the id fixes, or ``split``"""
    spec = gym.spec(env_id)
    creator: Callable[..., Any] | None = (
        load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    )
    assert creator is not None  # a registered env has an entry point
    fixed = {key: f"fixed by the env id {env_id}" for key in spec.kwargs}
    checked = check_kwargs(parameters(creator), kwargs, where, creator.__name__, {**fixed, **ENV_RESERVED})
    check_arguments(where, rules_of(creator), checked, ConfigError)
    return checked


def _check_policy_kwargs(policy_class: type, kwargs: Mapping[str, Any], where: str) -> dict[str, Any]:
    params = parameters(policy_class)
    checked = check_kwargs(params, kwargs, where, policy_class.__name__, POLICY_RESERVED)
    if checked.get("features_extractor_kwargs") is not None:
        extractor = params["features_extractor_class"].default
        checked["features_extractor_kwargs"] = check_kwargs(
            parameters(extractor),
            checked["features_extractor_kwargs"],
            f"{where}.features_extractor_kwargs",
            extractor.__name__,
            EXTRACTOR_RESERVED,
        )
    check_policy_kwargs(where.removesuffix(".policy_kwargs"), policy_class, checked, ConfigError)
    return checked


def algo_of(path: str | Path) -> str:
    """:param path: a config file named ``<algo>.yml``
    :return: the algorithm name
    :raises ConfigError: when the file name is not an algorithm's"""
    algo = Path(path).stem
    if algo not in ALGORITHMS:
        raise ConfigError(
            f"{path}: the file name must be <algo>.yml with algo one of {', '.join(ALGORITHMS)}"
        )
    return algo


def check_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Check every section of a config file named ``<algo>.yml``.

    :param path: the file
    :return: env id -> checked section
    :raises ConfigError: at the first problem, naming the file and the key
    """
    algo = algo_of(path)
    return {
        env_id: check_section(algo, env_id, section, f"{path}: {env_id}")
        for env_id, section in load_config(path).items()
    }


def merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """:param base: a section
    :param overrides: keys to replace; a mapping merges into a mapping of the same key
    :return: a new merged mapping (``base`` is not changed)"""
    merged = copy.deepcopy(dict(base))
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def assign(mapping: dict[str, Any], dotted_key: str, value: Any) -> None:
    """Set ``mapping[a][b][c] = value`` for ``dotted_key`` ``"a.b.c"``, making the inner mappings.

    :param mapping: the nested mapping, changed in place
    :param dotted_key: keys joined by dots
    :param value: the value
    """
    *parents, leaf = dotted_key.split(".")
    for part in parents:
        mapping = mapping.setdefault(part, {})
    mapping[leaf] = value


def parse_assignment(item: str, where: str) -> tuple[str, Any]:
    """:param item: ``key=value``, the value read as YAML (``true``, ``5.0e-4``, ``[1, 2]``); a string
        that is a number (``1e-5``, which YAML 1.1 leaves a string) becomes the float
    :param where: the option's name, for error messages
    :return: the (dotted) key and the value
    :raises ConfigError: for an item without ``=`` or a value that is not YAML"""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise ConfigError(f"{where} {item!r}: expected key=value, e.g. policy_kwargs.net_arch=[32,32]")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where} {item!r}: the value is not valid YAML: {exc}") from exc
    return key, _yaml_1_1_float(value)


def _yaml_1_1_float(value: Any) -> Any:
    """YAML 1.1 reads ``1e-5`` (no dot) as a string; on the command line it means the number."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def parse_assignments(items: list[str], where: str = "--set") -> dict[str, Any]:
    """Command-line overrides ``key=value``, with dotted keys for nested mappings
    (``policy_kwargs.net_arch=[32, 32]``) and values read as YAML.

    :param items: the ``key=value`` strings
    :param where: the option's name, for error messages
    :return: the nested mapping
    :raises ConfigError: see :func:`parse_assignment`
    """
    result: dict[str, Any] = {}
    for item in items:
        assign(result, *parse_assignment(item, where))
    return result


def resolve_hyperparams(
    algo: str,
    env_id: str,
    path: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    overrides_where: str = "--set",
) -> dict[str, Any]:
    """The checked section of ``env_id`` in a config file with ``overrides`` merged in.

    :param algo: algorithm name
    :param env_id: registered env id
    :param path: the config file (default: the project's ``zoo_configs/<algo>.yml``)
    :param overrides: keys to replace, e.g. from :func:`parse_assignments`
    :param overrides_where: where the overrides come from, for error messages
    :return: the hyperparameters
    :raises ConfigError: naming the file (or the overrides' origin) and the key
    """
    path = config_path(algo) if path is None else Path(path)
    sections = load_config(path)
    if env_id not in sections:
        raise ConfigError(f"{path}: no section for {env_id!r}; it has {', '.join(sections) or 'none'}")
    section = check_section(algo, env_id, sections[env_id], f"{path}: {env_id}")
    if not overrides:
        return section
    checked = check_section(
        algo, env_id, overrides, f"{overrides_where} ({algo}, {env_id})", section.get("policy")
    )
    return merge(section, checked)
