"""rl_zoo3 with sb3-rap's algorithms and envs.

``python -m sb3_rap.zoo train --algo rapsac --env DMC-cartpole-swingup-natural-v0 [rl_zoo3 train options]``
``python -m sb3_rap.zoo enjoy --algo rapsac --env DMC-cartpole-swingup-natural-v0 -f logs [enjoy options]``

Both run rl_zoo3's own ``train`` / ``enjoy`` (training loop, saving, evaluation, logging) after
registering the algorithms in ``rl_zoo3.ALGOS``, with these changes to the command line:

- ``--gym-packages sb3_rap.envs`` is added (it registers the env ids);
- ``train``: ``--conf-file`` defaults to the project's ``zoo_configs/<algo>.yml``, whose section for the env
  is checked first (unknown keys and wrong types are errors naming the key and the file);
  ``--env-kwargs`` is merged into the section's ``env_kwargs`` (rl_zoo3 alone would replace them, losing
  the action repeat); the evaluation env (``--eval-freq``) gets the same kwargs with ``split: eval``,
  the held-out distraction footage, unless ``--eval-env-kwargs`` is given;
- ``enjoy``: ``--no-render`` is added (the envs render ``rgb_array`` only) and ``split: eval``
  unless ``--env-kwargs`` names a split.

rl_zoo3 evaluates the values of ``--env-kwargs``, ``--eval-env-kwargs`` and ``--hyperparams`` as Python
(``image_size:32 fast_render:True split:"'eval'"``); this module reads ``--env-kwargs`` values as Python
literals only (``ast.literal_eval``), and checks the literal values of ``--hyperparams`` (``dict(...)``
included) as the config section's would be; both end the command with their message before rl_zoo3 runs.
"""

from __future__ import annotations

import argparse
import ast
import sys
from typing import Any

ENV_PACKAGE = "sb3_rap.envs"


def register_algos() -> None:
    """Add the sb3-rap algorithms to rl_zoo3's ``ALGOS`` (the dict that ``rl_zoo3``, ``rl_zoo3.train``,
    ``rl_zoo3.exp_manager`` and ``rl_zoo3.enjoy`` import by name)."""
    import rl_zoo3
    import rl_zoo3.enjoy
    import rl_zoo3.exp_manager
    import rl_zoo3.train

    from sb3_rap.algos.registry import ALGORITHMS

    for module in (rl_zoo3, rl_zoo3.train, rl_zoo3.exp_manager, rl_zoo3.enjoy):
        module.ALGOS.update({name: entry.cls for name, entry in ALGORITHMS.items()})


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    parser.add_argument("--algo")
    parser.add_argument("--env")
    parser.add_argument("-conf", "--conf-file")
    parser.add_argument("--env-kwargs", nargs="+")
    parser.add_argument("--eval-env-kwargs", nargs="+")
    parser.add_argument("-params", "--hyperparams", nargs="+")
    parser.add_argument("--gym-packages", nargs="+", default=[])
    return parser


def parse_kwargs(items: list[str] | None, option: str) -> dict[str, Any]:
    """:param items: rl_zoo3-style ``key:value`` strings
    :param option: the option's name, for error messages
    :return: the mapping, values read as Python literals
    :raises ValueError: for an item without ``:`` or a value that is not a literal"""
    result = {}
    for item in items or []:
        key, sep, text = item.partition(":")
        try:
            if not sep:
                raise ValueError
            result[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            raise ValueError(
                f"{option} {item!r}: expected key:value with a Python literal value, e.g. image_size:32 "
                f"fast_render:True split:\"'eval'\" (strings need quotes: rl_zoo3 evaluates the value)"
            ) from None
    return result


def _value(node: ast.expr) -> Any:
    """A literal, where a mapping may also be written ``dict(key=value, ...)`` as rl_zoo3 users do."""
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "dict"
        and not node.args
    ):
        return {keyword.arg: _value(keyword.value) for keyword in node.keywords}
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_value(item) for item in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict):
        keys = [key for key in node.keys if key is not None]
        if len(keys) < len(node.keys):  # a ``**mapping`` entry, as literal_eval finds
            raise ValueError(f"malformed node or string: {ast.unparse(node)}")
        return {ast.literal_eval(key): _value(value) for key, value in zip(keys, node.values)}
    return ast.literal_eval(node)


def parse_hyperparams(items: list[str] | None) -> dict[str, Any]:
    """:param items: rl_zoo3's ``--hyperparams key:value`` strings
    :return: those whose value is a literal (``dict(...)`` included), to be checked; rl_zoo3 evaluates the
        others (Python objects such as ``nn.ReLU``) itself, and the constructors check what they get"""
    result = {}
    for item in items or []:
        key, _, text = item.partition(":")
        try:
            result[key] = _value(ast.parse(text, mode="eval").body)
        except (ValueError, SyntaxError):
            pass
    return result


def format_kwargs(kwargs: dict[str, Any]) -> list[str]:
    """:return: ``key:value`` strings that rl_zoo3's ``StoreDict`` reads back to ``kwargs``"""
    return [f"{key}:{value!r}" for key, value in kwargs.items()]


def train_argv(argv: list[str]) -> list[str]:
    """:param argv: the ``train`` command line
    :return: rl_zoo3's ``train`` command line (see the module docstring)
    :raises sb3_rap.experiments.validation.ConfigError: for a bad config section, ``--env-kwargs`` or
        ``--hyperparams`` (checked as the section's overrides)"""
    from sb3_rap.algos.registry import ALGORITHMS
    from sb3_rap.experiments.config import ConfigError, check_env_kwargs, config_path, resolve_hyperparams
    from sb3_rap.validation import POSITIVE_INT, check_arguments

    known, rest = _parser().parse_known_args(argv)
    if known.algo not in ALGORITHMS or known.env is None:
        return _with_env_package(argv, known.gym_packages)
    conf = known.conf_file or str(config_path(known.algo))
    hyperparams = parse_hyperparams(known.hyperparams)
    n_envs = hyperparams.pop("n_envs", 1)  # rl_zoo3's, not the algorithm's
    check_arguments("--hyperparams", {"n_envs": POSITIVE_INT}, {"n_envs": n_envs}, ConfigError)
    section = resolve_hyperparams(known.algo, known.env, conf, hyperparams, "--hyperparams")
    cli_env = check_env_kwargs(known.env, parse_kwargs(known.env_kwargs, "--env-kwargs"), "--env-kwargs")
    env_kwargs = {**(section.get("env_kwargs") or {}), **cli_env}
    eval_kwargs = (
        parse_kwargs(known.eval_env_kwargs, "--eval-env-kwargs")
        if known.eval_env_kwargs
        else {**env_kwargs, "split": "eval"}
    )
    out = [*rest, "--algo", known.algo, "--env", known.env, "--conf-file", conf]
    if known.hyperparams:
        out += ["--hyperparams", *known.hyperparams]
    if env_kwargs:
        out += ["--env-kwargs", *format_kwargs(env_kwargs)]
    out += ["--eval-env-kwargs", *format_kwargs(eval_kwargs)]
    return _with_env_package(out, known.gym_packages)


def enjoy_argv(argv: list[str]) -> list[str]:
    """:param argv: the ``enjoy`` command line
    :return: rl_zoo3's ``enjoy`` command line (see the module docstring)"""
    known, _ = _parser().parse_known_args(argv)
    out = list(argv)
    if "--no-render" not in out:
        out.append("--no-render")
    if "split" not in parse_kwargs(known.env_kwargs, "--env-kwargs"):
        if known.env_kwargs:
            at = out.index("--env-kwargs") + 1
            out.insert(at, "split:'eval'")
        else:
            out += ["--env-kwargs", "split:'eval'"]
    return _with_env_package(out, known.gym_packages)


def _with_env_package(argv: list[str], packages: list[str]) -> list[str]:
    if ENV_PACKAGE in packages:
        return argv
    if "--gym-packages" in argv:
        at = argv.index("--gym-packages") + 1
        return [*argv[:at], ENV_PACKAGE, *argv[at:]]
    return [*argv, "--gym-packages", ENV_PACKAGE]


def main(argv: list[str] | None = None) -> None:
    """:param argv: ``train ...`` or ``enjoy ...`` (default: ``sys.argv[1:]``)"""
    argv = list(sys.argv[1:] if argv is None else argv)
    usage = "usage: python -m sb3_rap.zoo train|enjoy [rl_zoo3 options]"
    if argv[:1] in (["-h"], ["--help"]):
        print(f"{usage}\n\n{__doc__}")
        return
    if not argv or argv[0] not in ("train", "enjoy"):
        given = f"unknown command {argv[0]!r}" if argv else "no command"
        raise SystemExit(
            f"{usage}\npython -m sb3_rap.zoo: error: {given}; choose train or enjoy "
            "(--help for more; python -m sb3_rap.zoo train --help for rl_zoo3's options)"
        )
    command, rest = argv[0], argv[1:]
    register_algos()
    import rl_zoo3.enjoy
    import rl_zoo3.train

    try:
        new_argv = train_argv(rest) if command == "train" else enjoy_argv(rest)
    except ValueError as exc:  # bad input found before rl_zoo3 runs: the message, no traceback
        raise SystemExit(f"python -m sb3_rap.zoo {command}: error: {exc}") from exc
    saved, sys.argv = sys.argv, [f"rl_zoo3 {command}", *new_argv]
    try:
        (rl_zoo3.train.train if command == "train" else rl_zoo3.enjoy.enjoy)()
    finally:
        sys.argv = saved


if __name__ == "__main__":
    main()
