"""Small real environments and settings shared by the tests of RAP's peers (tests/test_peers*.py)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

import sb3_rap.envs  # noqa: F401  (registers the env ids)
from sb3_rap import DBCSAC, RAPSAC
from sb3_rap.algos.registry import ALGORITHMS

# Every registered algorithm, RAP first; its peers are the others (PixelSAC: no auxiliary loss).
ALGOS = [entry.cls for entry in ALGORITHMS.values()]
PEERS = [algo for algo in ALGOS if algo is not RAPSAC]

# Per-algorithm options that keep the heads tiny (only those with heads take them).
HEAD_KWARGS = {RAPSAC: dict(head_hidden=32), DBCSAC: dict(head_hidden=32)}


def tiny_kwargs(algo: type, pixels: bool = True, **overrides) -> dict:
    """Small networks and batches so a few hundred steps run in seconds on a CPU
    (``pixels``: CnnPolicy's conv encoder, else MlpPolicy's vector encoder)."""
    encoder = dict(features_dim=16, channels=8) if pixels else dict(features_dim=16, hidden=(32,))
    kwargs = dict(
        policy_kwargs=dict(net_arch=[32, 32], features_extractor_kwargs=encoder),
        batch_size=16,
        learning_starts=50,
        buffer_size=1000,
        seed=0,
        device="cpu",
        **HEAD_KWARGS.get(algo, {}),
    )
    kwargs.update(overrides)
    return kwargs


def make_pixel_cartpole(size: int = 32, max_episode_steps: int = 100) -> gym.Env:
    """The package's distracted cartpole-swingup: real dm_control rendering, 3 stacked frames of
    ``size x size`` (channel-first uint8), fast rendering, episodes of ``max_episode_steps`` agent steps."""
    env = gym.make("DMC-cartpole-swingup-natural-v0", image_size=size, fast_render=True)
    return TimeLimit(env.unwrapped, max_episode_steps)


def make_pendulum() -> gym.Env:
    """The state-based task (MlpPolicy)."""
    return gym.make("Pendulum-v1")
