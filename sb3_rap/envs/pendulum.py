"""Gymnasium's Pendulum swing-up from pixels, drawn with numpy over the same distracting backgrounds as
the DMC envs: a cheap pixel task that a CPU can learn in minutes (docs/envs.md, docs/learning.md).

The physics, reward and 200-step time limit are Gymnasium's ``Pendulum-v1``. One agent step repeats the
action for ``action_repeat`` physics steps and sums their rewards. The frame is a blue "sky" (background
by DBC's colour rule) with the orange rod and a grey pivot drawn on it; the background source replaces
the sky. ``distractors`` adds pendulums drawn the same way that swing on their own (no torque), each at a
pivot drawn per episode: moving objects that neither the actions nor the rewards depend on.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from gymnasium.envs.classic_control.pendulum import PendulumEnv

from sb3_rap.envs.backgrounds import composite, make_background
from sb3_rap.envs.pixel_env import PixelEnv
from sb3_rap.validation import PENDULUM_RULES, check_call, check_id_kwargs

SKY, ROD, PIVOT = (40, 60, 230), (240, 140, 30), (90, 90, 90)


def draw_pendulum(
    theta: float, size: int, distractors: tuple[tuple[float, float, float], ...] = ()
) -> np.ndarray:
    """The pendulum at angle ``theta`` (0 = upright, counter-clockwise positive, as Gymnasium's), pivoted
    at the centre, drawn over the distractor pendulums.

    :param theta: angle in radians
    :param size: image side length
    :param distractors: ``(theta, x, y)`` of each distractor: its angle and its pivot in pixels
    :return: ``(size, size, 3)`` uint8 RGB frame
    """
    frame = np.empty((size, size, 3), np.uint8)
    frame[:] = SKY
    ys, xs = np.mgrid[0:size, 0:size].astype(np.float64)
    centre = (size - 1) / 2.0
    for angle, x, y in (*distractors, (theta, centre, centre)):
        _draw_rod(frame, xs, ys, angle, np.array([x, y]))
    return frame


def _draw_rod(frame: np.ndarray, xs: np.ndarray, ys: np.ndarray, theta: float, pivot: np.ndarray) -> None:
    """The rod from ``pivot`` (x, y; y down) at angle ``theta``, and its pivot, onto ``frame``."""
    size = frame.shape[0]
    length, half_width = 0.4 * size, max(1.0, 0.06 * size)
    tip = pivot - length * np.array([math.sin(theta), math.cos(theta)])
    seg = tip - pivot
    # distance of every pixel to the segment pivot -> tip
    t = np.clip(((xs - pivot[0]) * seg[0] + (ys - pivot[1]) * seg[1]) / float(seg @ seg), 0.0, 1.0)
    dist = np.hypot(xs - (pivot[0] + t * seg[0]), ys - (pivot[1] + t * seg[1]))
    frame[dist <= half_width] = ROD
    frame[np.hypot(xs - pivot[0], ys - pivot[1]) <= half_width] = PIVOT


class PixelPendulumEnv(PixelEnv):
    """Pendulum swing-up seen as stacked frames over a background.

    :param background: ``"none"`` (blue sky), ``"natural"`` (real video), ``"noise"`` or ``"color"``
    :param split: ``"train"`` or ``"eval"``: disjoint footage / distinct random streams
    :param image_size: frames are ``image_size x image_size``
    :param frame_stack: number of stacked frames in an observation
    :param action_repeat: physics steps per agent step
    :param episode_frames: episode length in physics steps (Gymnasium's limit: 200)
    :param video_dir: footage for ``natural``; ``None`` for ``$SB3_RAP_VIDEO_DIR`` or packaged clips
    :param max_frames: at most this many video frames per clip and split
    :param distractors: pendulums drawn like the agent's that swing without torque, each from Gymnasium's
        initial state distribution at a pivot drawn uniformly over the frame at every reset (from the
        split's distraction stream); the agent's is drawn over them
    :param render_mode: ``None`` or ``"rgb_array"`` (the newest observed frame)
    :param id_kwargs: the arguments a registered id fixes (set by the registration, refused if contradicted)
    """

    argument_rules = PENDULUM_RULES

    def __init__(
        self,
        background: str = "natural",
        split: str = "train",
        image_size: int = 48,
        frame_stack: int = 3,
        action_repeat: int = 2,
        episode_frames: int = 200,
        video_dir: str | os.PathLike | None = None,
        max_frames: int = 1000,
        distractors: int = 0,
        render_mode: str | None = None,
        id_kwargs: dict[str, Any] | None = None,
    ):
        check_call(PixelPendulumEnv, self, locals())
        check_id_kwargs(type(self).__name__, id_kwargs, locals())
        self.background_kind = background
        self.image_size = image_size
        self.episode_frames = episode_frames
        self._pendulum = PendulumEnv()
        self._distractors = [PendulumEnv() for _ in range(distractors)]
        self._pivots = np.zeros((distractors, 2))
        self._background = make_background(background, split, image_size, video_dir, max_frames)
        self._set_up(
            split=split,
            render_mode=render_mode,
            frame_stack=frame_stack,
            frame_shape=(image_size, image_size),
            action_shape=(1,),
            action_repeat=action_repeat,
            max_episode_steps=self.steps_of(episode_frames, action_repeat),
            render_fps=self.fps_of(self._pendulum.dt, action_repeat),
        )
        self._background_name, self._frames = background, 0

    def _observe(self) -> np.ndarray:
        distractors = tuple((float(d.state[0]), x, y) for d, (x, y) in zip(self._distractors, self._pivots))
        frame = draw_pendulum(float(self._pendulum.state[0]), self.image_size, distractors)
        if self._background is not None:
            frame = composite(frame, self._background.next(self._rng))
        return frame

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: a random initial angle and velocity (Gymnasium's), a new background clip.

        :param seed: seeds the initial states and the distraction stream
        :param options: unused
        :return: ``(observation, info)``
        """
        super().reset(seed=seed)
        self._pendulum.reset(seed=self._reseed(seed))  # None: the pendulum's own stream goes on
        self._frames = 0
        if self._distractors:  # Gymnasium's initial states and the pivots, from the distraction stream
            assert self._rng is not None  # _reseed drew it
            for distractor in self._distractors:
                distractor.state = self._rng.uniform([-np.pi, -1.0], [np.pi, 1.0])
            self._pivots = self._rng.uniform(0, self.image_size - 1, size=self._pivots.shape)
        if self._background is not None:
            self._background_name = self._background.reset(self._rng)
        return self._stack.reset(self._observe()), {"background": self._background_name}

    def step(self, action: np.ndarray):
        """Repeat ``action`` (in ``[-1, 1]``, scaled to Gymnasium's torque bound 2) for ``action_repeat``
        physics steps, summing the rewards.

        :return: ``(observation, reward, terminated, truncated, info)``
        """
        torque = np.clip(np.asarray(action, np.float32), -1.0, 1.0) * self._pendulum.max_torque
        reward = 0.0
        for _ in range(self.action_repeat):
            _, r, _, _, _ = self._pendulum.step(torque)
            for distractor in self._distractors:
                distractor.step(np.zeros(1, np.float32))
            reward += float(r)
            self._frames += 1
            if self._frames >= self.episode_frames:
                break
        obs = self._stack.push(self._observe())
        return obs, reward, False, self._frames >= self.episode_frames, {"background": self._background_name}
