"""A replay buffer for frame-stacked image observations that stores each frame once."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

# Spare frames allocated beyond one per stored transition, as a fraction, for the frames of each
# episode's first observation; the store grows by at least this fraction when a stream needs more.
FRAME_HEADROOM = 1 / 8


class FrameStackReplayBuffer(ReplayBuffer):
    """SB3 ``ReplayBuffer`` for channel-first frame-stacked images ``(n_stack * frame_channels, H, W)``
    that keeps each frame once in a ring of frames; a transition keeps the numbers of its
    ``n_stack`` obs frames and ``n_stack`` next_obs frames, and sampling gathers them back.

    Nothing about the padding at episode starts is assumed: an obs frame reuses the frame at the
    same place in its env's previous next_obs when the two are equal (always so inside an
    episode); a next_obs frame reuses the obs frame one place later when equal (the stack shift);
    any other frame, and always the newest next_obs frame, is stored (a run of equal frames in a
    new stack, like reset-frame padding, once). Stacks are rebuilt bit-exactly whatever the env
    does, at one frame per env step inside an episode plus the distinct frames of each episode's
    first obs (1 with the reset frame repeated, 2 with zero padding) instead of ``2 * n_stack``.

    Memory bound: by these rules a transition references only frames of the previous transition
    of its env or frames stored with it, so none older than ``n_stack`` steps, and the ring only
    has to hold what the last ``buffer_size / n_envs + n_stack`` steps stored. It starts with
    ``n_envs * (buffer_size / n_envs + n_stack) * (1 + FRAME_HEADROOM)`` frames; if a stream
    stores more (episodes shorter than about 8 steps per extra frame stored at their start), it
    grows by at least ``FRAME_HEADROOM`` before overwriting a frame that a stored transition uses.
    The worst case, ``2 * n_stack`` frames per env step, needs stacks that never shift.

    Terminal observations (``infos[i]["terminal_observation"]``, passed by SB3 as next_obs), dones
    and ``handle_timeout_termination`` are handled as in SB3's ``ReplayBuffer``; for the same
    stream, ``_get_samples`` returns the same tensors as SB3's, drawing ``env_indices`` the same way.

    :param buffer_size: Max number of transitions (divided among the envs, as in SB3)
    :param observation_space: channel-first uint8 image ``Box(0, 255, (n_stack * frame_channels, H, W))``
    :param action_space: Action space
    :param device: PyTorch device of the sampled tensors
    :param n_envs: Number of parallel environments; each has its own stream
    :param optimize_memory_usage: must be False (this buffer already stores each frame once)
    :param handle_timeout_termination: do not treat a done due to a time limit
        (``infos[i]["TimeLimit.truncated"]``) as a termination, as in SB3
    :param frame_channels: channels of one frame (3 for RGB, 1 for grayscale)
    """

    frames: np.ndarray  # (capacity, frame_channels, H, W): frame number m lives at m % capacity
    obs_frames: np.ndarray  # (buffer_size, n_envs, n_stack) int64 frame numbers of obs
    next_obs_frames: np.ndarray  # (buffer_size, n_envs, n_stack) int64 frame numbers of next_obs
    oldest_frame: np.ndarray  # (buffer_size,) oldest frame number referenced by the transitions of a slot

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        frame_channels: int = 3,
    ):
        if optimize_memory_usage:
            raise ValueError(
                "FrameStackReplayBuffer already stores each frame once: use optimize_memory_usage=False "
                "(SB3's variant cannot be combined with handle_timeout_termination)."
            )
        self.n_stack = _check_frame_stack_space(observation_space, frame_channels)
        # ReplayBuffer.__init__ would allocate (and check the RAM for) full obs and next_obs arrays.
        super(ReplayBuffer, self).__init__(
            buffer_size, observation_space, action_space, device, n_envs=n_envs
        )
        self.buffer_size = max(buffer_size // n_envs, 1)
        self.optimize_memory_usage = False
        self.handle_timeout_termination = handle_timeout_termination
        self.frame_channels = frame_channels

        frame_shape = (frame_channels, *self.obs_shape[1:])
        capacity = int(np.ceil(n_envs * (self.buffer_size + self.n_stack) * (1 + FRAME_HEADROOM)))
        self.frames = np.zeros((capacity, *frame_shape), dtype=observation_space.dtype)
        self.n_frames = 0  # frames stored so far: the next frame's number
        self.obs_frames = np.zeros((self.buffer_size, n_envs, self.n_stack), dtype=np.int64)
        self.next_obs_frames = np.zeros((self.buffer_size, n_envs, self.n_stack), dtype=np.int64)
        self.oldest_frame = np.zeros(self.buffer_size, dtype=np.int64)
        self.last_next_obs_frames = np.full((n_envs, self.n_stack), -1, dtype=np.int64)  # -1: none yet

        action_dtype = self._maybe_cast_dtype(action_space.dtype)
        self.actions = np.zeros((self.buffer_size, n_envs, self.action_dim), dtype=action_dtype)
        self.rewards = np.zeros((self.buffer_size, n_envs), dtype=np.float32)
        self.dones = np.zeros((self.buffer_size, n_envs), dtype=np.float32)
        self.timeouts = np.zeros((self.buffer_size, n_envs), dtype=np.float32)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        stacks = (self.n_envs, self.n_stack, *self.frames.shape[1:])
        obs, next_obs = np.asarray(obs).reshape(stacks), np.asarray(next_obs).reshape(stacks)
        new_frames: list[np.ndarray] = []

        # obs frame k reuses frame k of the env's previous next_obs where they are equal.
        last = self.last_next_obs_frames
        obs_match = (last >= 0) & _frames_equal(obs, self.frames[last % len(self.frames)])
        obs_frames = np.where(obs_match, last, -1)
        self._number_new_frames(obs, obs_frames, obs_match, new_frames)

        # next_obs frame k reuses obs frame k + 1 where equal (the stack shift); the newest is new.
        next_match = np.zeros_like(obs_match)
        next_match[:, :-1] = _frames_equal(next_obs[:, :-1], obs[:, 1:])
        next_obs_frames = np.full_like(obs_frames, -1)
        next_obs_frames[:, :-1] = np.where(next_match[:, :-1], obs_frames[:, 1:], -1)
        self._number_new_frames(next_obs, next_obs_frames, next_match, new_frames)

        # The oldest frame still referenced once this transition is stored: references only move
        # forward from one transition to the next of an env, so it is the oldest one of the oldest
        # surviving slot (pos + 1 when full; with buffer_size 1 that is pos, older: still safe).
        oldest = obs_frames.min()
        if self.full or self.pos > 0:
            oldest = min(oldest, self.oldest_frame[(self.pos + 1) % self.buffer_size if self.full else 0])
        self._reserve(len(new_frames), oldest)
        for frame in new_frames:
            self.frames[self.n_frames % len(self.frames)] = frame
            self.n_frames += 1

        self.obs_frames[self.pos] = obs_frames
        self.next_obs_frames[self.pos] = next_obs_frames
        self.oldest_frame[self.pos] = obs_frames.min()
        self.last_next_obs_frames = next_obs_frames
        self.actions[self.pos] = np.array(action).reshape((self.n_envs, self.action_dim))
        self.rewards[self.pos] = np.array(reward)
        self.dones[self.pos] = np.array(done)
        if self.handle_timeout_termination:
            self.timeouts[self.pos] = np.array([info.get("TimeLimit.truncated", False) for info in infos])

        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True
            self.pos = 0

    def _number_new_frames(
        self, stacks: np.ndarray, numbers: np.ndarray, match: np.ndarray, new_frames: list[np.ndarray]
    ) -> None:
        """Give the frames of ``stacks`` (n_envs, n_stack, ...) that match nothing (``match`` False)
        numbers of frames to store, in ``numbers``, and append them to ``new_frames``; a frame equal
        to the one stored just before it in its stack is stored once.

        Only a frame stored in this same call is reused here: reusing an older one could keep a
        frame referenced for ever and break the ring's bound.
        """
        for env, k in zip(*np.nonzero(~match)):
            if k > 0 and not match[env, k - 1] and np.array_equal(stacks[env, k], stacks[env, k - 1]):
                numbers[env, k] = numbers[env, k - 1]
            else:
                numbers[env, k] = self.n_frames + len(new_frames)
                new_frames.append(stacks[env, k])

    def _reserve(self, n_new: int, oldest: int) -> None:
        """Grow the ring if storing ``n_new`` frames would overwrite frame ``oldest`` or a later one.
        Live frames keep their numbers and move to ``number % new_capacity``.
        """
        needed = self.n_frames + n_new - oldest
        capacity = len(self.frames)
        if needed <= capacity:
            return
        frames = np.zeros(
            (max(needed, int(capacity * (1 + FRAME_HEADROOM))), *self.frames.shape[1:]), self.frames.dtype
        )
        for start in range(oldest, self.n_frames, 4096):  # in chunks: no temporary copy of the whole ring
            numbers = np.arange(start, min(start + 4096, self.n_frames))
            frames[numbers % len(frames)] = self.frames[numbers % capacity]
        self.frames = frames

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> ReplayBufferSamples:
        # Same draw as SB3's ReplayBuffer, so that a seeded sample picks the same transitions.
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        obs = self._normalize_obs(self.stacked_observations(self.obs_frames[batch_inds, env_indices]), env)
        next_obs = self._normalize_obs(
            self.stacked_observations(self.next_obs_frames[batch_inds, env_indices]), env
        )
        assert isinstance(obs, np.ndarray) and isinstance(next_obs, np.ndarray)  # a Box space's
        data = (
            obs,
            self.actions[batch_inds, env_indices, :],
            next_obs,
            # Only dones that are not due to timeouts (timeouts stay zero without timeout handling)
            (self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])).reshape(
                -1, 1
            ),
            self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env),
        )
        # fancy indexing made fresh arrays: share their memory instead of copying (a 9x84x84 batch is 8 MB)
        return ReplayBufferSamples(*(self.to_torch(array, copy=False) for array in data))

    def stacked_observations(self, numbers: np.ndarray) -> np.ndarray:
        """The stacked observations of rows of frame numbers (of ``obs_frames`` or ``next_obs_frames``),
        shaped ``(len(numbers), *obs_shape)``: a fresh array."""
        return self.frames[numbers % len(self.frames)].reshape(len(numbers), *self.obs_shape)

    def to_torch(self, array: np.ndarray, copy: bool = True) -> th.Tensor:
        """On CUDA, through pinned host memory with a non-blocking copy (no host wait per sample);
        elsewhere SB3's ``as_tensor``."""
        if self.device.type != "cuda":
            return super().to_torch(array, copy)
        return th.from_numpy(np.ascontiguousarray(array)).pin_memory().to(self.device, non_blocking=True)

    def __getstate__(self) -> dict[str, Any]:
        # Until the ring wraps, only its first n_frames slots hold frames: pickle just those (a view).
        state = self.__dict__.copy()
        state["frames"] = self.frames[: self.n_frames]
        state["frame_capacity"] = len(self.frames)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        capacity = state.pop("frame_capacity")
        frames = state["frames"]
        if len(frames) < capacity:
            state["frames"] = np.zeros((capacity, *frames.shape[1:]), frames.dtype)
            state["frames"][: len(frames)] = frames
        self.__dict__.update(state)


def _frames_equal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether frames match bit for bit, for arrays of frames (..., frame_channels, H, W)."""
    return (a == b).reshape(*a.shape[:-3], -1).all(axis=-1)


def _check_frame_stack_space(observation_space: spaces.Space, frame_channels: int) -> int:
    """The number of stacked frames of a channel-first frame-stacked image space, or a ValueError
    that says which buffer to use instead."""
    if isinstance(observation_space, spaces.Dict):
        raise ValueError(  # noqa: TRY004 - the documented error for an unsupported space, as below
            "FrameStackReplayBuffer needs a Box image observation space; use SB3's DictReplayBuffer for Dict spaces."
        )
    if not is_image_space(observation_space, check_channels=False):
        raise ValueError(
            f"FrameStackReplayBuffer needs a uint8 Box(0, 255, (n_stack * frame_channels, H, W)) image space, "
            f"got {observation_space}; use SB3's ReplayBuffer for other observations."
        )
    if frame_channels < 1:
        raise ValueError(f"frame_channels must be >= 1, got {frame_channels}")
    assert isinstance(observation_space, spaces.Box)  # is_image_space checked it
    channels, _, width = observation_space.shape
    if width % frame_channels == 0 and width < channels:
        raise ValueError(
            f"Observation space {observation_space} looks channel-last; FrameStackReplayBuffer needs "
            "channel-first stacks (wrap the env with VecTransposeImage)."
        )
    if channels % frame_channels != 0 or channels // frame_channels < 2:
        raise ValueError(
            f"Observation space {observation_space} is not a stack of 2 or more frames of {frame_channels} "
            "channels (set frame_channels); for unstacked images use SB3's ReplayBuffer."
        )
    return channels // frame_channels
