"""The registered ids (docs/ARCHITECTURE.md) and their entry points."""

from __future__ import annotations

import importlib

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

import sb3_rap.envs
from sb3_rap.envs.registration import register_envs

EXPECTED = (
    [
        f"DMC-{task}-{bg}-v0"
        for task in ("cartpole-swingup", "cheetah-run", "finger-spin", "walker-walk")
        for bg in ("none", "natural", "noise", "color")
    ]
    + [
        "DMC-v0",
        "Robosuite-Door-v0",
        "Robosuite-Door-distracted-v0",
        "Robosuite-TwoArmPegInHole-v0",
        "Robosuite-TwoArmPegInHole-distracted-v0",
        "Highway-pixels-v0",
        "CARLA-Town04-v0",
    ]
    + [
        f"PixelPendulum-{bg}{d}-v0"
        for bg in ("none", "natural", "noise", "color")
        for d in ("", "-distractor")
    ]
)


def test_every_id_is_registered_on_import_with_a_loadable_entry_point():
    assert sorted(sb3_rap.envs.env_ids()) == sorted(EXPECTED)
    for env_id in EXPECTED:
        creator = load_env_creator(gym.spec(env_id).entry_point)
        assert issubclass(creator, gym.Env)


def test_registration_is_idempotent_as_rl_zoo_imports_the_package():
    importlib.import_module("sb3_rap.envs")  # what rl_zoo3 --gym-packages sb3_rap.envs does
    before = dict(gym.registry)
    register_envs()
    assert dict(gym.registry) == before
    kwargs = gym.spec("DMC-cheetah-run-natural-v0").kwargs
    fixed = {"domain": "cheetah", "task": "run", "background": "natural"}
    assert kwargs == {**fixed, "id_kwargs": fixed}  # id_kwargs: the env refuses a contradicting argument
