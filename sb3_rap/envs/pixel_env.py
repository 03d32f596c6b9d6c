"""The conventions every sb3-rap env keeps (docs/ARCHITECTURE.md, "Environment conventions") as code."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from sb3_rap.envs.frame_stack import FrameStacker
from sb3_rap.envs.splits import distraction_rng


class PixelEnv(gym.Env):
    """Base of the project's envs: observations are channel-first uint8 stacks of ``frame_stack`` RGB
    frames (the reset frame repeated), actions ``Box(-1, 1)``, one agent step ``action_repeat`` frames
    whose rewards are summed, ``render()`` the newest observed frame, and ``split`` the distraction stream.

    A subclass calls :meth:`_set_up` in its ``__init__`` and :meth:`_reseed` at the start of ``reset``.
    """

    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012 - as gymnasium.Env declares it

    def _set_up(
        self,
        *,
        split: str,
        render_mode: str | None,
        frame_stack: int,
        frame_shape: tuple[int, int],
        action_shape: tuple[int, ...],
        action_repeat: int,
        max_episode_steps: int,
        render_fps: int,
    ) -> None:
        """Make the spaces, the frame stack and the attributes every env has.

        :param split: ``"train"`` or ``"eval"``
        :param render_mode: ``None`` or ``"rgb_array"``
        :param frame_stack: frames in an observation
        :param frame_shape: ``(height, width)`` of a frame
        :param action_shape: shape of an action
        :param action_repeat: frames per agent step
        :param max_episode_steps: episode length in agent steps
        :param render_fps: agent steps per second of simulated time"""
        self.split = split
        self.render_mode = render_mode
        self.action_repeat = action_repeat
        self.max_episode_steps = max_episode_steps
        self.action_space = gym.spaces.Box(-1.0, 1.0, action_shape, np.float32)
        self._stack = FrameStacker(frame_stack, *frame_shape)
        self.observation_space = self._stack.space
        self.metadata = {**self.metadata, "render_fps": render_fps}
        self._rng: np.random.Generator | None = None

    @staticmethod
    def steps_of(frames: int, action_repeat: int) -> int:
        """Episode length in agent steps.

        :return: agent steps of an episode of ``frames`` frames (the last step may be cut short)"""
        return math.ceil(frames / action_repeat)

    @staticmethod
    def fps_of(frame_seconds: float, action_repeat: int) -> int:
        """``render_fps``.

        :return: agent steps per second when a frame is ``frame_seconds`` of simulated time"""
        return round(1.0 / (frame_seconds * action_repeat))

    def _reseed(self, seed: int | None, simulator_seed: bool = True) -> int | None:
        """At a seeded (or the first) reset, draw a new distraction stream of the split from ``np_random``.

        :param seed: the seed ``reset`` got (``super().reset(seed=seed)`` must have run)
        :param simulator_seed: also draw a seed for the simulator's initial states, before the stream's
        :return: that seed when one was drawn, else None (the simulator goes on with its own stream)"""
        if seed is None and self._rng is not None:
            return None
        if not simulator_seed:
            self._rng = distraction_rng(int(self.np_random.integers(2**31)), self.split)
            return None
        task_seed, distraction_seed = self.np_random.integers(2**31, size=2)
        self._rng = distraction_rng(int(distraction_seed), self.split)
        return int(task_seed)

    @staticmethod
    def rescale(action: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """An action of the convention for a simulator with other bounds.

        :param action: in ``[-1, 1]`` (clipped to it)
        :return: the action mapped affinely onto ``[low, high]``, float64"""
        action = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        return low + (action + 1.0) * 0.5 * (high - low)

    def render(self) -> np.ndarray | None:
        """The newest observed frame.

        :return: ``(H, W, 3)`` (CARLA: ``(H, 5W, 3)``), or ``None`` without ``render_mode``"""
        return self._stack.latest.copy() if self.render_mode == "rgb_array" else None
