"""FrameStackReplayBuffer: bit-identical to SB3's ReplayBuffer on the same stream, one frame per transition."""

from __future__ import annotations

import pickle
from unittest import mock

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

from sb3_rap.buffers import FrameStackReplayBuffer


# ---------------------------------------------------------------- helpers
class StackedStream:
    """Transitions as SB3's off-policy loop hands them to ``add`` for a VecEnv of frame-stacked
    image envs: next_obs is the terminal observation at a done, and obs the reset one after it.

    Frames come from a small palette so that equal frames (reset frame equal to the last one,
    repeated frames) happen often. ``padding``: "reset" repeats the reset frame, "zero" pads with
    zeros, "unshifted" draws every stack at random (no frame-stack structure at all).
    """

    def __init__(
        self,
        rng,
        n_envs,
        n_stack,
        frame_shape,
        padding,
        episode_steps=(1, 6),
        palette_size=3,
        terminate_prob=0.1,
    ):
        self.rng, self.n_envs, self.n_stack, self.padding = rng, n_envs, n_stack, padding
        self.episode_steps, self.terminate_prob = episode_steps, terminate_prob
        self.palette = rng.integers(0, 256, (palette_size, *frame_shape), dtype=np.uint8)
        self.stacks = [self._reset_stack() for _ in range(n_envs)]
        self.steps = [0] * n_envs
        self.lengths = [self._length() for _ in range(n_envs)]

    def _frame(self):
        return self.palette[self.rng.integers(len(self.palette))]

    def _length(self):
        return int(self.rng.integers(self.episode_steps[0], self.episode_steps[1] + 1))

    def _reset_stack(self):
        if self.padding == "unshifted":
            return [self._frame() for _ in range(self.n_stack)]
        first = self._frame()
        pad = first if self.padding == "reset" else np.zeros_like(first)
        return [pad] * (self.n_stack - 1) + [first]

    def step(self):
        obs = np.stack([np.concatenate(s) for s in self.stacks])
        next_obs, dones, infos = np.empty_like(obs), np.zeros(self.n_envs, dtype=bool), []
        for i in range(self.n_envs):
            if self.padding == "unshifted":
                next_stack = [self._frame() for _ in range(self.n_stack)]
            else:
                next_stack = self.stacks[i][1:] + [self._frame()]
            self.steps[i] += 1
            truncated = self.steps[i] >= self.lengths[i]
            terminated = not truncated and self.rng.random() < self.terminate_prob
            next_obs[i] = np.concatenate(next_stack)
            info = {}
            if truncated or terminated:
                dones[i] = True
                info = {"terminal_observation": next_obs[i].copy(), "TimeLimit.truncated": truncated}
                next_stack, self.steps[i], self.lengths[i] = self._reset_stack(), 0, self._length()
            infos.append(info)
            self.stacks[i] = next_stack
        actions = self.rng.uniform(-1, 1, (self.n_envs, 2)).astype(np.float32)
        rewards = self.rng.normal(size=self.n_envs).astype(np.float32)
        return obs, next_obs, actions, rewards, dones, infos


def image_space(n_stack, frame_channels, size=8):
    return spaces.Box(0, 255, (n_stack * frame_channels, size, size), dtype=np.uint8)


ACTION_SPACE = spaces.Box(-1, 1, (2,), dtype=np.float32)


def make_buffers(buffer_size, n_stack, frame_channels, n_envs, handle_timeout_termination=True, size=8):
    kwargs = dict(n_envs=n_envs, handle_timeout_termination=handle_timeout_termination, device="cpu")
    space = image_space(n_stack, frame_channels, size)
    ours = FrameStackReplayBuffer(buffer_size, space, ACTION_SPACE, frame_channels=frame_channels, **kwargs)
    return ours, ReplayBuffer(buffer_size, space, ACTION_SPACE, **kwargs)


def samples_with_envs(buffer, batch_inds, env_inds):
    """``_get_samples`` with the env index of each sample given instead of drawn."""
    with mock.patch.object(np.random, "randint", return_value=env_inds):
        return buffer._get_samples(batch_inds)


def assert_same_samples(ours, reference):
    """Every stored (slot, env) transition samples to the same tensors from both buffers."""
    assert (ours.pos, ours.full, ours.size()) == (reference.pos, reference.full, reference.size())
    slots, n_envs = reference.size(), reference.n_envs
    batch_inds, env_inds = np.repeat(np.arange(slots), n_envs), np.tile(np.arange(n_envs), slots)
    got = samples_with_envs(ours, batch_inds, env_inds)
    want = samples_with_envs(reference, batch_inds, env_inds)
    for name in ("observations", "actions", "next_observations", "dones", "rewards"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape and th.equal(a, b), name
    assert got.discounts is None and want.discounts is None


def storage_bytes(buffer):
    return sum(v.nbytes for v in vars(buffer).values() if isinstance(v, np.ndarray))


# ---------------------------------------------------------------- equivalence on synthetic streams
@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_envs=st.integers(1, 3),
    n_stack=st.integers(2, 3),
    frame_channels=st.sampled_from([1, 3]),
    slots=st.integers(1, 8),
    steps=st.integers(1, 40),
    padding=st.sampled_from(["reset", "zero", "unshifted"]),
    handle_timeout_termination=st.booleans(),
    pickle_at=st.integers(0, 40),
)
def test_same_samples_as_sb3(
    seed, n_envs, n_stack, frame_channels, slots, steps, padding, handle_timeout_termination, pickle_at
):
    rng = np.random.default_rng(seed)
    ours, reference = make_buffers(
        slots * n_envs, n_stack, frame_channels, n_envs, handle_timeout_termination
    )
    stream = StackedStream(rng, n_envs, n_stack, (frame_channels, 8, 8), padding)
    for step in range(steps):
        if step == pickle_at:  # a pickled copy goes on exactly where the original was
            ours, reference = pickle.loads(pickle.dumps(ours)), pickle.loads(pickle.dumps(reference))
        transition = stream.step()
        ours.add(*transition)
        reference.add(*transition)
        assert_same_samples(ours, reference)


def test_ring_grows_for_stacks_that_do_not_shift():
    rng = np.random.default_rng(0)
    ours, reference = make_buffers(10, 3, 3, n_envs=1)
    capacity = len(ours.frames)
    stream = StackedStream(rng, 1, 3, (3, 8, 8), "unshifted", palette_size=50)
    for _ in range(60):
        transition = stream.step()
        ours.add(*transition)
        reference.add(*transition)
        assert_same_samples(ours, reference)
    assert len(ours.frames) > capacity
    # Bounded by what the last buffer_size + n_stack steps stored: at most 2 * n_stack frames each.
    assert len(ours.frames) <= (10 + 3) * 2 * 3


@pytest.mark.parametrize(
    "padding, first, then", [("reset", 1 + 1, 1), ("zero", 2 + 1, 1), ("unshifted", 3 + 3, 3)]
)
def test_frames_stored_per_transition(padding, first, then):
    """Inside an episode one frame per transition; the first transition also stores the distinct
    frames of the reset obs (reset frame repeated: 1, zeros + reset frame: 2). Stacks that do not
    shift store every next_obs frame."""
    ours, _ = make_buffers(100, 3, 3, n_envs=1)
    stream = StackedStream(
        np.random.default_rng(1), 1, 3, (3, 8, 8), padding, (10**9, 10**9), 10_000, terminate_prob=0
    )
    stored = []
    for _ in range(5):
        before = ours.n_frames
        ours.add(*stream.step())
        stored.append(ours.n_frames - before)
    assert stored == [first] + [then] * 4


@pytest.mark.parametrize("padding", ["reset", "zero"])
def test_bytes_per_transition_about_one_frame(padding):
    n_stack, frame_channels, size, buffer_size, n_envs = 3, 3, 84, 512, 2
    ours, reference = make_buffers(buffer_size, n_stack, frame_channels, n_envs, size=size)
    capacity = len(ours.frames)
    stream = StackedStream(
        np.random.default_rng(2),
        n_envs,
        n_stack,
        (frame_channels, size, size),
        padding,
        (20, 40),
        terminate_prob=0,
    )
    for _ in range(buffer_size // n_envs + 100):  # fill and wrap around
        ours.add(*stream.step())
    assert ours.full and len(ours.frames) == capacity
    frame_bytes = frame_channels * size * size
    per_transition = storage_bytes(ours) / buffer_size
    assert frame_bytes < per_transition < 1.15 * frame_bytes + 128
    assert storage_bytes(reference) / storage_bytes(ours) >= 5


def test_pickle_of_a_partly_filled_buffer_holds_only_the_stored_frames():
    ours, _ = make_buffers(1000, 3, 3, n_envs=1, size=84)
    stream = StackedStream(np.random.default_rng(3), 1, 3, (3, 84, 84), "reset", (20, 40), terminate_prob=0)
    for _ in range(100):
        ours.add(*stream.step())
    frame_bytes = 3 * 84 * 84
    # the stored frames plus the rest (slot arrays, the spaces' bounds), not the whole ring
    assert len(pickle.dumps(ours)) < ours.n_frames * frame_bytes + 500_000 < 0.15 * ours.frames.nbytes
    copy = pickle.loads(pickle.dumps(ours))
    assert copy.frames.shape == ours.frames.shape and np.array_equal(copy.frames, ours.frames)


@pytest.mark.parametrize(
    "space, kwargs, message",
    [
        (spaces.Dict({"image": image_space(2, 3)}), {}, "DictReplayBuffer"),
        (spaces.Box(-1, 1, (6,), dtype=np.float32), {}, "use SB3's ReplayBuffer for other observations"),
        (spaces.Box(0, 255, (3, 8, 8), dtype=np.uint8), {}, "unstacked images use SB3's ReplayBuffer"),
        (spaces.Box(0, 255, (6, 8, 8), dtype=np.uint8), {"frame_channels": 4}, "set frame_channels"),
        (spaces.Box(0, 255, (84, 84, 9), dtype=np.uint8), {}, "VecTransposeImage"),
        (image_space(2, 3), {"optimize_memory_usage": True}, "optimize_memory_usage=False"),
    ],
)
def test_rejects_what_it_cannot_store(space, kwargs, message):
    with pytest.raises(ValueError, match=message):
        FrameStackReplayBuffer(16, space, ACTION_SPACE, **kwargs)


# ---------------------------------------------------------------- real envs through SB3's SAC
class RandomFramesEnv(gym.Env):
    """Channel-last RGB frames drawn from the env's seeded generator; terminates at random,
    truncated by a TimeLimit."""

    def __init__(self, size):
        self.observation_space = spaces.Box(0, 255, (size, size, 3), dtype=np.uint8)
        self.action_space = spaces.Box(-1, 1, (1,), dtype=np.float32)

    def _frame(self):
        return self.np_random.integers(0, 256, self.observation_space.shape, dtype=np.uint8)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._frame(), {}

    def step(self, action):
        return self._frame(), float(action[0]), bool(self.np_random.random() < 0.05), False, {}


def make_env(stacking, size, n_envs=2, n_stack=3):
    """A VecEnv of frame-stacked RandomFramesEnvs: gymnasium's FrameStackObservation (repeated reset
    frame or zeros) transposed channel-first, or SB3's VecFrameStack (zeros; SAC transposes it)."""

    def single():
        env = gym.wrappers.TimeLimit(RandomFramesEnv(size), max_episode_steps=9)
        if stacking == "VecFrameStack":
            return env
        env = gym.wrappers.FrameStackObservation(env, n_stack, padding_type=stacking)
        space = spaces.Box(0, 255, (3 * n_stack, size, size), dtype=np.uint8)
        return gym.wrappers.TransformObservation(
            env, lambda o: o.transpose(0, 3, 1, 2).reshape(space.shape), space
        )

    env = DummyVecEnv([single] * n_envs)
    return VecFrameStack(env, n_stack) if stacking == "VecFrameStack" else env


def make_sac(stacking, buffer_class, learning_starts, size=16, policy="MlpPolicy"):
    return SAC(
        policy,
        make_env(stacking, size),
        buffer_size=60,  # 30 slots per env: wraps around
        learning_starts=learning_starts,
        batch_size=16,
        replay_buffer_class=buffer_class,
        policy_kwargs=dict(net_arch=[16])
        if policy == "MlpPolicy"
        else dict(net_arch=[16], features_extractor_kwargs=dict(features_dim=16)),
        seed=0,
        device="cpu",
    )


@pytest.mark.parametrize("stacking", ["reset", "zero", "VecFrameStack"])
def test_same_samples_as_sb3_from_real_env(stacking):
    """SB3's own collection loop (terminal observations, timeouts, 2 envs) fills both buffers."""
    ours, reference = (
        make_sac(stacking, FrameStackReplayBuffer, 10**6),
        make_sac(stacking, ReplayBuffer, 10**6),
    )
    assert ours.observation_space.shape == (9, 16, 16)
    ours.learn(200)
    reference.learn(200)
    assert reference.replay_buffer.full  # wrapped around
    assert reference.replay_buffer.dones.any() and reference.replay_buffer.timeouts.any()
    assert_same_samples(ours.replay_buffer, reference.replay_buffer)


def test_sac_cnn_policy_trains_and_replay_buffer_round_trips(tmp_path):
    """CnnPolicy SAC with this buffer trains to the very same weights as with SB3's (same batches),
    and save_replay_buffer / load_replay_buffer restore sampling bit-exactly."""
    models = []
    for buffer_class in (
        FrameStackReplayBuffer,
        ReplayBuffer,
    ):  # one after the other: SB3 seeds at construction
        models.append(make_sac("VecFrameStack", buffer_class, 100, size=36, policy="CnnPolicy"))
        models[-1].learn(300)
    ours, reference = models
    assert isinstance(ours.replay_buffer, FrameStackReplayBuffer) and ours.replay_buffer.full
    for a, b in zip(ours.policy.state_dict().values(), reference.policy.state_dict().values(), strict=True):
        assert th.equal(a, b)

    ours.save_replay_buffer(tmp_path / "ours.pkl")
    reference.save_replay_buffer(tmp_path / "reference.pkl")
    # The pickle is the storage (frames, short episodes here: 1.7 per transition) and little more.
    assert (tmp_path / "ours.pkl").stat().st_size < storage_bytes(ours.replay_buffer) + 100_000
    assert (tmp_path / "reference.pkl").stat().st_size > 3 * (tmp_path / "ours.pkl").stat().st_size
    loaded = make_sac("VecFrameStack", FrameStackReplayBuffer, 100, size=36, policy="CnnPolicy")
    loaded.load_replay_buffer(tmp_path / "ours.pkl")
    assert_same_samples(loaded.replay_buffer, reference.replay_buffer)
    np.random.seed(3)
    got = loaded.replay_buffer.sample(32)
    np.random.seed(3)
    want = ours.replay_buffer.sample(32)
    assert all(th.equal(a, b) for a, b in zip(got[:5], want[:5]))
    loaded.learn(20, reset_num_timesteps=False)  # and goes on collecting into the loaded buffer


@pytest.mark.parametrize(
    "device",
    [
        "cpu",
        pytest.param("cuda", marks=pytest.mark.skipif(not th.cuda.is_available(), reason="no CUDA device")),
    ],
)
def test_samples_reach_the_device_with_the_stored_values(device):
    """On CUDA the copy goes through pinned memory without blocking; the values are the buffer's."""
    space = spaces.Box(0, 255, (6, 8, 8), np.uint8)
    buffer = FrameStackReplayBuffer(10, space, spaces.Box(-1, 1, (1,)), device=device)
    rng = np.random.default_rng(0)
    obs = rng.integers(0, 255, (1, 6, 8, 8), dtype=np.uint8)
    for _ in range(4):
        next_obs = np.concatenate([obs[:, 3:], rng.integers(0, 255, (1, 3, 8, 8), dtype=np.uint8)], 1)
        buffer.add(obs, next_obs, np.zeros((1, 1)), np.ones(1), np.zeros(1), [{}])
        obs = next_obs
    array = rng.integers(0, 255, (4, 6, 8, 8), dtype=np.uint8)
    tensor = buffer.to_torch(array)
    assert tensor.device.type == device
    assert th.equal(tensor.cpu(), th.from_numpy(array))
    assert buffer.sample(4).observations.device.type == device
