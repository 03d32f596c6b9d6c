"""Small real environments and settings shared by the tests of RAP's peers (tests/test_peers*.py)."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.wrappers import AddRenderObservation, TimeLimit, TransformObservation

from sb3_rap import DBCSAC, RAPSAC, DrQSAC, MICoSAC, PixelSAC

# Every algorithm of the comparison, RAP first; PixelSAC is the no-auxiliary-loss baseline.
ALGOS = [RAPSAC, MICoSAC, DBCSAC, DrQSAC, PixelSAC]
PEERS = [MICoSAC, DBCSAC, DrQSAC, PixelSAC]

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
    """dm_control cartpole-swingup rendered to a channel-first uint8 (3, size, size) image."""
    import shimmy

    gym.register_envs(shimmy)
    env = gym.make(
        "dm_control/cartpole-swingup-v0",
        render_mode="rgb_array",
        render_kwargs={"width": size, "height": size, "camera_id": 0},
    )
    quality = env.unwrapped._env.physics.model.vis.quality
    quality.shadowsize, quality.offsamples = 0, 0  # ~6x faster CPU rendering; fine for tests
    env = AddRenderObservation(env, render_only=True)
    space = gym.spaces.Box(0, 255, (3, size, size), np.uint8)
    env = TransformObservation(env, lambda obs: np.ascontiguousarray(obs.transpose(2, 0, 1)), space)
    return TimeLimit(env, max_episode_steps)


def make_pendulum() -> gym.Env:
    """The state-based task (MlpPolicy)."""
    return gym.make("Pendulum-v1")


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Tiny networks on a shared 2-core machine run ~10x faster on one thread (no contention)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
