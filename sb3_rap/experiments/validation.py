"""Check keyword arguments read from a data file against the constructor that will take them.

A key the constructor (or a constructor its ``**kwargs`` reach) does not accept, or a value whose
type does not fit the annotation, is a :class:`ConfigError` that names the key and where it came
from. Values come from ``yaml.safe_load``: numbers, strings, booleans, None, lists and mappings;
an annotation that only a Python object fits (a class, a callable) accepts none of them.
"""

from __future__ import annotations

import collections.abc
import difflib
import inspect
import re
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

# YAML 1.1 (PyYAML) reads 5e-4 as a string: a float needs a dot (5.0e-4).
_YAML_FLOAT_TRAP = re.compile(r"[-+]?\d+e[-+]?\d+", re.IGNORECASE)


class ConfigError(ValueError):
    """A config names an unknown key, gives a value of the wrong type, or is not readable."""


@dataclass(frozen=True)
class Param:
    """One keyword argument of a constructor.

    :param hint: its resolved type annotation (``Any`` when it has none or it cannot be resolved)
    :param default: its default (``inspect.Parameter.empty`` when it has none)
    """

    hint: Any
    default: Any


def parameters(factory: Callable) -> dict[str, Param]:
    """Every keyword argument that ``factory`` accepts: for a class, those of its ``__init__`` and,
    while an ``__init__`` passes ``**kwargs`` on, those of the next ``__init__`` up its MRO (the first
    definition of a name wins).

    :param factory: a class or a function
    :return: name -> :class:`Param`
    """
    functions = (
        [factory]
        if not isinstance(factory, type)
        else [klass.__dict__["__init__"] for klass in inspect.getmro(factory) if "__init__" in klass.__dict__]
    )
    params: dict[str, Param] = {}
    for function in functions:
        signature = inspect.signature(function)
        for name, p in signature.parameters.items():
            if name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                params.setdefault(name, Param(_resolve(function, name, p.annotation), p.default))
        if not any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values()):
            break
    return params


def _resolve(function: Callable, name: str, annotation: Any) -> Any:
    if annotation is inspect.Parameter.empty:
        return Any
    if not isinstance(annotation, str):
        return annotation
    holder = types.SimpleNamespace(__annotations__={name: annotation})
    try:
        return typing.get_type_hints(holder, globalns=getattr(function, "__globals__", {}))[name]
    except Exception:  # noqa: BLE001 - an alias not imported at run time (e.g. SB3's GymEnv): unchecked
        return Any


def matches(value: Any, hint: Any) -> bool:
    """:param value: a value read from YAML
    :param hint: a type annotation
    :return: whether ``value`` fits ``hint`` (a list fits a tuple or a sequence; an int fits a float)"""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(matches(value, arg) for arg in args)
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if origin in (list, tuple, collections.abc.Sequence) or hint in (list, tuple):
        if not isinstance(value, (list, tuple)):
            return False
        if origin is tuple and args and args[-1] is not Ellipsis:
            return len(value) == len(args) and all(matches(v, a) for v, a in zip(value, args))
        return all(matches(v, args[0]) for v in value) if args else True
    if origin in (dict, collections.abc.Mapping) or hint is dict:
        if not isinstance(value, dict):
            return False
        key_hint, value_hint = args if args else (Any, Any)
        return all(matches(k, key_hint) and matches(v, value_hint) for k, v in value.items())
    if isinstance(hint, type) and origin is None:
        return isinstance(value, hint)
    return False  # Callable, type[...]: no YAML value is one


def _wants_tuple(hint: Any) -> bool:
    """Whether a YAML list for ``hint`` must become a tuple (it fits a tuple and no list or sequence)."""
    members = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
    origins = {typing.get_origin(m) or m for m in members}
    return tuple in origins and not origins & {list, collections.abc.Sequence}


def type_name(hint: Any) -> str:
    """:return: a short readable name of an annotation, e.g. ``float | Callable[[float], float]``"""
    if isinstance(hint, type) and typing.get_origin(hint) is None:
        return hint.__name__
    return re.sub(r"(?:\w+\.)+(\w+)", r"\1", str(hint)).replace("NoneType", "None")


def check_kwargs(
    params: Mapping[str, Param],
    kwargs: Mapping[str, Any],
    where: str,
    owner: str,
    reserved: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Check ``kwargs`` against the keyword arguments ``params`` of what will receive them.

    :param params: the accepted keyword arguments, e.g. ``parameters(RAPSAC)``
    :param kwargs: the keyword arguments, as read from a data file
    :param where: the file and the key path they sit under, for error messages
    :param owner: the name of what receives them, for error messages
    :param reserved: names that must not be given here, with the reason (set elsewhere, fixed, ...)
    :return: the keyword arguments with lists turned into tuples where only a tuple fits
    :raises ConfigError: for an unknown or reserved key, or a value of the wrong type
    """
    reserved = reserved or {}
    checked = {}
    for key, value in kwargs.items():
        if key in reserved:
            raise ConfigError(f"{where}: {key!r} cannot be set here: {reserved[key]}")
        if key not in params:
            known = [k for k in params if k not in reserved]
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise ConfigError(
                f"{where}: unknown key {key!r} for {owner}.{hint} Known keys: {', '.join(sorted(known))}"
            )
        expected = params[key].hint
        if not matches(value, expected):
            trap = ""
            if isinstance(value, str) and _YAML_FLOAT_TRAP.fullmatch(value):
                trap = f" (YAML reads {value} as a string: write a float with a dot, e.g. 5.0e-4)"
            raise ConfigError(
                f"{where}: {key!r} must be {type_name(expected)}, got {type(value).__name__} {value!r}{trap}"
            )
        checked[key] = tuple(value) if isinstance(value, list) and _wants_tuple(expected) else value
    return checked
