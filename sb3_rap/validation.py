"""The allowed values of every constructor argument: one table of rules per kind (algorithm, policy,
encoder, env, run options), checked before anything is built.

A class names its table in ``argument_rules`` (a subclass's table adds to its parents', see
:func:`rules_of`); its ``__init__`` calls :func:`check_call` first. ``sb3-rap check-config``, ``sb3-rap
run`` and ``python -m sb3_rap.zoo`` apply the same tables to config values
(:mod:`sb3_rap.experiments.config`). A bad value is a ``ValueError`` that names the argument, the value
and what is allowed; a misspelt keyword is a ``TypeError`` that names the class the user called.
"""

from __future__ import annotations

import difflib
import inspect
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_rap.experiments.validation import parameters
from sb3_rap.nn.init import WEIGHT_INITS
from sb3_rap.nn.losses import RAP_FORMS
from sb3_rap.objectives.rap import METRIC_UNITS, NEXT_STATE_DISTANCES, NEXT_STATE_ENCODERS, REWARD_SCALES


class Rule:
    """A set of allowed values: ``accepts(value)``, and ``description`` for error messages."""

    if TYPE_CHECKING:  # a field, a class attribute or a property of each rule

        @property
        def description(self) -> str: ...

    def accepts(self, value: Any) -> bool:
        raise NotImplementedError


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


@dataclass(frozen=True)
class Int(Rule):
    """An integer in ``[low, high]`` (no bool, no float)."""

    low: int
    high: int | None = None

    @property
    def description(self) -> str:
        return (
            f"an integer >= {self.low}" if self.high is None else f"an integer in [{self.low}, {self.high}]"
        )

    def accepts(self, value: Any) -> bool:
        return _is_int(value) and value >= self.low and (self.high is None or value <= self.high)


@dataclass(frozen=True)
class Real(Rule):
    """A number (not NaN; infinite only with ``infinite``) above ``low`` (strictly with ``open_low``) and
    at most ``high``."""

    low: float | None = None
    high: float | None = None
    open_low: bool = False
    infinite: bool = False

    @property
    def description(self) -> str:
        kind = "a number" if self.infinite else "a finite number"
        if self.low is not None and self.high is not None:
            return f"{kind} in {'(' if self.open_low else '['}{self.low:g}, {self.high:g}]"
        if self.low is not None:
            return f"{kind} {'>' if self.open_low else '>='} {self.low:g}"
        return kind

    def accepts(self, value: Any) -> bool:
        if not _is_real(value) or math.isnan(value) or (math.isinf(value) and not self.infinite):
            return False
        above = self.low is None or (value > self.low if self.open_low else value >= self.low)
        return above and (self.high is None or value <= self.high)


@dataclass(frozen=True)
class OneOf(Rule):
    """One of the given values."""

    options: tuple

    @property
    def description(self) -> str:
        return (
            repr(self.options[0])
            if len(self.options) == 1
            else "one of " + ", ".join(map(repr, self.options))
        )

    def accepts(self, value: Any) -> bool:
        return any(type(value) is type(o) and value == o for o in self.options)  # True is not 1


@dataclass(frozen=True)
class Flag(Rule):
    """True or False."""

    description: str = "True or False"

    def accepts(self, value: Any) -> bool:
        return isinstance(value, (bool, np.bool_))


@dataclass(frozen=True)
class Instance(Rule):
    """An instance of ``types``, described as ``description``."""

    types: type | tuple[type, ...]
    description: str

    def accepts(self, value: Any) -> bool:
        return isinstance(value, self.types)


@dataclass(frozen=True)
class Subclass(Rule):
    """A class derived from ``base``."""

    base: type

    @property
    def description(self) -> str:
        return f"a subclass of {self.base.__name__}"

    def accepts(self, value: Any) -> bool:
        return isinstance(value, type) and issubclass(value, self.base)


@dataclass(frozen=True)
class Either(Rule):
    """A value that one of ``rules`` accepts."""

    rules: tuple[Rule, ...]
    text: str | None = None

    @property
    def description(self) -> str:
        return self.text or " or ".join(r.description for r in self.rules)

    def accepts(self, value: Any) -> bool:
        return any(r.accepts(value) for r in self.rules)


def optional(rule: Rule) -> Rule:
    """:return: ``rule``, or None"""
    return Either((OneOf((None,)), rule), f"None or {rule.description}")


@dataclass(frozen=True)
class Seq(Rule):
    """A list or tuple of at least ``min_len`` items that ``item`` accepts."""

    item: Rule
    min_len: int = 0

    @property
    def description(self) -> str:
        return f"a {'non-empty ' if self.min_len else ''}list or tuple, each {self.item.description}"

    def accepts(self, value: Any) -> bool:
        return (
            isinstance(value, (list, tuple))
            and len(value) >= self.min_len
            and all(map(self.item.accepts, value))
        )


@dataclass(frozen=True)
class Fields(Rule):
    """A list or tuple with one item per rule, ``(a, b)``; with ``increasing``, ``a < b``."""

    items: tuple[Rule, ...]
    increasing: bool = False

    @property
    def description(self) -> str:
        items = ", ".join(r.description for r in self.items)
        return f"a pair ({items}) with the first < the second" if self.increasing else f"a tuple ({items})"

    def accepts(self, value: Any) -> bool:
        if not isinstance(value, (list, tuple)) or len(value) != len(self.items):
            return False
        if not all(r.accepts(v) for r, v in zip(self.items, value)):
            return False
        return not self.increasing or value[0] < value[1]


@dataclass(frozen=True)
class Keys(Rule):
    """A dict of exactly ``keys``, each value accepted by ``value``."""

    keys: tuple[str, ...]
    value: Rule

    @property
    def description(self) -> str:
        return f"a dict with keys {', '.join(map(repr, self.keys))}, each {self.value.description}"

    def accepts(self, value: Any) -> bool:
        return (
            isinstance(value, dict)
            and set(value) == set(self.keys)
            and all(map(self.value.accepts, value.values()))
        )


class Device(Rule):
    """A torch device (``"auto"`` is SB3's: CUDA when there is one)."""

    description = "'auto', a torch device name such as 'cpu' or 'cuda:0', or a torch.device"

    def accepts(self, value: Any) -> bool:
        if isinstance(value, th.device) or value == "auto":
            return True
        try:
            th.device(value)
        except (RuntimeError, TypeError):
            return False
        return True


class AutoEntCoef(Rule):
    """SAC's entropy coefficient: a number >= 0, "auto" or "auto_<initial value > 0>"."""

    description = "a finite number >= 0, 'auto' or 'auto_<initial value > 0>' (e.g. 'auto_0.1')"

    def accepts(self, value: Any) -> bool:
        if not isinstance(value, str):
            return Real(0.0).accepts(value)
        if value == "auto":
            return True
        prefix, _, initial = value.partition("_")
        try:
            return prefix == "auto" and Real(0.0, open_low=True).accepts(float(initial))
        except ValueError:
            return False


# ------------------------------------------------------------------ rules used in several tables
POSITIVE_INT = Int(1)
COUNT = Int(0)
FLAG = Flag()
COEF = Real(0.0)  # a loss weight
POSITIVE = Real(0.0, open_low=True)
RATE = Real(0.0, 1.0)  # tau, gamma
SIGMA_BOUNDS = Fields((POSITIVE, POSITIVE), increasing=True)
PATH = Instance((str, os.PathLike), "a path (str or os.PathLike)")
TEXT = Instance(str, "a string")
MAPPING = Instance(dict, "a dict")
# the envs' own tuples (sb3_rap.envs.splits.SPLITS, backgrounds.BACKGROUNDS), which import this module
SPLIT = OneOf(("train", "eval"))
RENDER_MODE = OneOf((None, "rgb_array"))
BACKGROUND = OneOf(("none", "natural", "noise", "color"))
PORT = Int(1, 65535)

# ------------------------------------------------------------------ algorithms (MetricSAC and its peers)
ALGORITHM_RULES: dict[str, Rule] = {
    "learning_rate": Either(
        # collections.abc.Callable is an ABC at run time; typeshed gives it as typing's special form
        (POSITIVE, Instance(Callable, "a schedule")),  # type: ignore[arg-type]
        "a finite number > 0 or a schedule (a callable of the remaining progress)",
    ),
    "buffer_size": POSITIVE_INT,
    "learning_starts": COUNT,
    "batch_size": POSITIVE_INT,
    "tau": RATE,
    "encoder_tau": RATE,
    "gamma": RATE,
    "train_freq": Either((POSITIVE_INT, Fields((POSITIVE_INT, OneOf(("step", "episode")))))),
    "gradient_steps": Either(
        (POSITIVE_INT, OneOf((-1,))), "an integer >= 1, or -1 (as many as environment steps)"
    ),
    "initial_updates": Either((COUNT, OneOf((-1,))), "an integer >= 0, or -1 (as many as learning_starts)"),
    "action_noise": optional(Instance(ActionNoise, "an ActionNoise")),
    "replay_buffer_class": optional(Subclass(ReplayBuffer)),
    "replay_buffer_kwargs": optional(MAPPING),
    "optimize_memory_usage": FLAG,
    "n_steps": POSITIVE_INT,
    "ent_coef": AutoEntCoef(),
    "ent_coef_learning_rate": POSITIVE,
    "target_update_interval": POSITIVE_INT,
    "actor_update_interval": POSITIVE_INT,
    "target_entropy": Either((OneOf(("auto",)), Real())),
    "aux_update": OneOf(("separate", "joint")),
    "critic_loss": OneOf(("mse", "huber")),
    "max_grad_norm": optional(Real(0.0, open_low=True, infinite=True)),
    "mixed_precision": Either((FLAG, OneOf(("auto",))), "True, False or 'auto'"),
    "weight_init": OneOf(WEIGHT_INITS),
    "objective_trains_norm_affine": FLAG,
    "objective_trains_trunk": FLAG,
    "stats_window_size": POSITIVE_INT,
    "tensorboard_log": optional(PATH),
    "policy_kwargs": optional(MAPPING),
    "verbose": Int(0, 2),
    "seed": optional(Int(0, 2**32 - 1)),
    "device": Device(),
}
RAPSAC_RULES: dict[str, Rule] = {  # "preset" is added by RAPSAC from its PRESETS
    "rap_coef": optional(COEF),
    "dynamics_coef": COEF,
    "reward_coef": optional(COEF),
    "angle_weight": optional(Either((OneOf(("auto",)), COEF))),
    "reward_correction": FLAG,
    "learned_dynamics": FLAG,
    "next_state_distance": optional(OneOf(NEXT_STATE_DISTANCES)),
    "rap_huber": optional(FLAG),
    "rap_form": optional(OneOf(RAP_FORMS)),
    "reward_sigma_bounds": optional(SIGMA_BOUNDS),
    "dynamics_sigma_bounds": SIGMA_BOUNDS,
    "residual_dynamics": optional(FLAG),
    "next_state_encoder": optional(OneOf(NEXT_STATE_ENCODERS)),
    "absorbing_terminals": FLAG,
    "reward_scale": OneOf(REWARD_SCALES),
    "metric_units": optional(OneOf(METRIC_UNITS)),
    "heads_train_encoder": optional(FLAG),
    "metric_projection": FLAG,
    "head_hidden": POSITIVE_INT,
    "critic_loss": optional(ALGORITHM_RULES["critic_loss"]),
    "max_grad_norm": ALGORITHM_RULES["max_grad_norm"],
    "aux_update": optional(ALGORITHM_RULES["aux_update"]),
}
MICOSAC_RULES: dict[str, Rule] = {"mico_weight": COEF, "beta": COEF}
DBCSAC_RULES: dict[str, Rule] = {
    "bisim_coef": COEF,
    "dynamics_coef": COEF,
    "reward_coef": COEF,
    "dynamics_sigma_bounds": SIGMA_BOUNDS,
    "head_hidden": POSITIVE_INT,
    "per_dimension": FLAG,
}
DRQSAC_RULES: dict[str, Rule] = {"image_pad": COUNT, "n_augmentations": POSITIVE_INT}

# ------------------------------------------------------------------ policy and encoders
_LAYERS = Seq(POSITIVE_INT)
POLICY_RULES: dict[str, Rule] = {
    "net_arch": optional(Either((_LAYERS, Keys(("pi", "qf"), _LAYERS)))),
    "activation_fn": Subclass(th.nn.Module),
    "log_std_bounds": Fields((Real(), Real()), increasing=True),
    "features_extractor_class": Subclass(BaseFeaturesExtractor),
    "features_extractor_kwargs": optional(MAPPING),
    "normalize_images": FLAG,
    "optimizer_class": Subclass(th.optim.Optimizer),
    "optimizer_kwargs": optional(MAPPING),
    "n_critics": POSITIVE_INT,
    "actor_encoder": OneOf(("tied", "shared")),
    "critic_input": OneOf(("embedding", "rms", "running_rms", "coordinate_rms")),
    "use_sde": Either((OneOf((False,)),), "False (gSDE is not supported)"),
    "log_std_init": Real(),
    "use_expln": FLAG,
    "clip_mean": Real(0.0, open_low=True),
}
PIXEL_ENCODER_RULES: dict[str, Rule] = {
    "features_dim": POSITIVE_INT,
    "kernels": Seq(POSITIVE_INT, min_len=1),
    "channels": POSITIVE_INT,
    "strides": Seq(POSITIVE_INT, min_len=1),
    "normalized_image": FLAG,
}
VECTOR_ENCODER_RULES: dict[str, Rule] = {"features_dim": POSITIVE_INT, "hidden": _LAYERS}

# ------------------------------------------------------------------ envs
_STACKED = {"frame_stack": POSITIVE_INT, "split": SPLIT, "render_mode": RENDER_MODE}
DMC_RULES: dict[str, Rule] = {
    **_STACKED,
    "domain": TEXT,
    "task": TEXT,
    "background": BACKGROUND,
    "image_size": POSITIVE_INT,
    "action_repeat": optional(POSITIVE_INT),
    "episode_frames": POSITIVE_INT,
    "camera_id": optional(COUNT),
    "fast_render": FLAG,
    "video_dir": optional(PATH),
    "max_frames": POSITIVE_INT,
    "max_videos": optional(POSITIVE_INT),
}
PENDULUM_RULES: dict[str, Rule] = {
    **_STACKED,
    "background": BACKGROUND,
    "image_size": Int(8),
    "action_repeat": POSITIVE_INT,
    "episode_frames": POSITIVE_INT,
    "video_dir": optional(PATH),
    "max_frames": POSITIVE_INT,
    "distractors": Int(0),
}
ROBOSUITE_RULES: dict[str, Rule] = {
    **_STACKED,
    "task": TEXT,
    "distracted": FLAG,
    "image_size": POSITIVE_INT,
    "camera": TEXT,
    "horizon": POSITIVE_INT,
    "control_freq": POSITIVE,
    "reward_shaping": FLAG,
    "robots": optional(Either((TEXT, Seq(TEXT, min_len=1)))),
}
HIGHWAY_RULES: dict[str, Rule] = {
    **_STACKED,
    "image_size": POSITIVE_INT,
    "lanes": POSITIVE_INT,
    "vehicles": COUNT,
    "episode_steps": POSITIVE_INT,
    "policy_frequency": POSITIVE_INT,
    "simulation_frequency": POSITIVE_INT,
    "distance_scale": Real(),
    "collision_penalty": COEF,
}
CARLA_RULES: dict[str, Rule] = {
    **_STACKED,
    "host": TEXT,
    "port": PORT,
    "timeout": POSITIVE,
    "town": TEXT,
    "image_size": POSITIVE_INT,
    "fov": Real(0.0, 180.0, open_low=True),
    "action_repeat": POSITIVE_INT,
    "episode_frames": POSITIVE_INT,
    "frame_seconds": POSITIVE,
    "num_vehicles": COUNT,
    "collision_penalty": COEF,
    "steer_penalty": COEF,
    "traffic_manager_port": PORT,
}

# ------------------------------------------------------------------ experiment runs
RUN_OPTIONS_RULES: dict[str, Rule] = {
    "eval_freq": POSITIVE_INT,
    "eval_episodes": POSITIVE_INT,
    "checkpoint_freq": optional(COUNT),
    "diagnostics_freq": optional(COUNT),
    "device": Device(),
    "threads": optional(POSITIVE_INT),
    "progress_bar": FLAG,
    "verbose": Int(0, 2),
}
RUNNER_RULES: dict[str, Rule] = {
    "backend": OneOf(("local", "ray")),
    "workers": POSITIVE_INT,
    "cpus_per_run": POSITIVE,
}


def rules_of(klass: Any) -> dict[str, Rule]:
    """:param klass: a class (or any callable; without ``argument_rules`` it has no rules)
    :return: its ``argument_rules`` over those of its bases (a subclass's rule wins)"""
    rules: dict[str, Rule] = {}
    for base in reversed(getattr(klass, "__mro__", ())):
        rules.update(base.__dict__.get("argument_rules", {}))
    return rules


def check_arguments(
    where: str, rules: Mapping[str, Rule], values: Mapping[str, Any], error: type[ValueError] = ValueError
) -> None:
    """:param where: what takes the values (a class name, a config file and key), for the message
    :param rules: name -> rule; names without a rule, and rules without a value, are not checked
    :param values: name -> value
    :param error: the exception class to raise
    :raises ValueError: (``error``) for the first value its rule does not accept"""
    for name, rule in rules.items():
        if name in values and not rule.accepts(values[name]):
            raise error(
                f"{where + ': ' if where else ''}{name} must be {rule.description}, got {values[name]!r}"
            )


def as_pair(bounds: Sequence[float]) -> tuple[float, float]:
    """:param bounds: a ``(low, high)`` argument that its rule has checked, a list (from a config) included
    :return: it as a tuple"""
    low, high = bounds
    return low, high


def keyword_defaults(factory: Callable) -> dict[str, Any]:
    """Keyword defaults, read where they are stated.

    :param factory: a class or a function
    :return: the defaults of its own arguments by name, so that a class passing them on (an algorithm to
        its objective) states none of them again"""
    parameters = inspect.signature(factory).parameters.values()
    return {p.name: p.default for p in parameters if p.default is not p.empty}


def check_call(klass: type[Any], instance: object, values: Mapping[str, Any]) -> None:
    """The first line of an ``__init__`` (``check_call(Klass, self, locals())``): its arguments against
    ``Klass.argument_rules``, and the keywords it passes on (its ``**kwargs``) against the ``__init__``s
    that take them, both errors naming the class of ``instance`` (the one the user called).

    :raises ValueError: for a value out of its range
    :raises TypeError: for a keyword no ``__init__`` takes
    """
    owner = type(instance).__name__
    check_arguments(owner, klass.__dict__.get("argument_rules", {}), values)
    signature = inspect.signature(klass.__init__).parameters.values()
    passed_on = next((p.name for p in signature if p.kind is p.VAR_KEYWORD), None)
    if passed_on is None:
        return
    accepted = parameters(klass)
    for key in values[passed_on]:
        if key not in accepted:
            close = difflib.get_close_matches(key, list(accepted), n=1)
            hint = f". Did you mean {close[0]!r}?" if close else ""
            raise TypeError(f"{owner}() got an unexpected keyword argument {key!r}{hint}")


def check_policy_kwargs(
    where: str, policy_class: type, policy_kwargs: Mapping[str, Any], error: type[ValueError] = ValueError
) -> None:
    """The values of ``policy_kwargs`` against the policy's rules and those of its encoder
    (``features_extractor_kwargs`` against ``features_extractor_class``, or the policy's default one).

    :param where: what received them, for the message
    :param policy_class: the policy class
    :param policy_kwargs: its keyword arguments
    :param error: the exception class to raise
    """
    check_arguments(f"{where} policy_kwargs", rules_of(policy_class), policy_kwargs, error)
    extractor = policy_kwargs.get("features_extractor_class")
    if not isinstance(extractor, type):
        extractor = parameters(policy_class)["features_extractor_class"].default
    check_arguments(
        f"{where} features_extractor_kwargs",
        rules_of(extractor),
        policy_kwargs.get("features_extractor_kwargs") or {},
        error,
    )


def check_id_kwargs(owner: str, id_kwargs: Mapping[str, Any] | None, values: Mapping[str, Any]) -> None:
    """Refuse an argument that contradicts the registered id that fixes it.

    :param owner: the env class name
    :param id_kwargs: the arguments the id fixes (set by the registration), None when made directly
    :param values: the arguments given
    """
    for name, fixed in (id_kwargs or {}).items():
        if values[name] != fixed:
            raise ValueError(
                f"{owner}: {name}={values[name]!r} contradicts the env id, which fixes {name}={fixed!r}: "
                f"make the id that names {values[name]!r} instead, or leave {name} out (ids: docs/envs.md)"
            )


_DICT_HELP = (
    "the encoder reads one array. For vectors, flatten them (gymnasium.wrappers.FlattenObservation) and use "
    "'MlpPolicy'; for images, keep the image key (gymnasium.wrappers.TransformObservation(env, lambda obs: "
    "obs[key], env.observation_space[key])) and use 'CnnPolicy'"
)


def check_observation_space(owner: str, space: spaces.Space) -> None:
    """:raises ValueError: for a Dict or Tuple observation space, saying what to do instead"""
    if isinstance(space, (spaces.Dict, spaces.Tuple)):
        raise ValueError(  # noqa: TRY004 - the documented error for an unsupported space
            f"{owner} does not support {type(space).__name__} observation spaces ({space}): {_DICT_HELP}."
        )


def check_policy(owner: str, policy: Any, aliases: Mapping[str, type]) -> type:
    """:param owner: the algorithm's class name
    :param policy: the policy argument, an alias or a class
    :param aliases: the algorithm's ``policy_aliases``
    :return: the policy class
    :raises ValueError: for an unknown alias (MultiInputPolicy: Dict observations are not supported)"""
    if isinstance(policy, type):
        return policy
    if policy in aliases:
        return aliases[policy]
    if policy == "MultiInputPolicy":
        raise ValueError(
            f"{owner}: 'MultiInputPolicy' is not supported, nor are Dict observations: {_DICT_HELP}."
        )
    raise ValueError(
        f"{owner}: policy must be one of {', '.join(map(repr, aliases))} or a MetricSACPolicy subclass, "
        f"got {policy!r}. 'CnnPolicy' reads channel-first uint8 images (float images with "
        "policy_kwargs=dict(normalize_images=False)); 'MlpPolicy' reads vectors."
    )
