"""Frame stacking inside the env: channel-first uint8 stacks, the reset frame repeated to fill the stack."""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np


class FrameStacker:
    """Keeps the last ``k`` frames and returns them stacked along the channel axis.

    :param k: number of frames in a stack
    :param height: frame height in pixels
    :param width: frame width in pixels
    :param channels: channels of a frame (3: RGB; the replay buffer's ``frame_channels``)
    """

    def __init__(self, k: int, height: int, width: int, channels: int = 3):
        if k < 1:
            raise ValueError(f"frame_stack must be >= 1, got {k}")
        self.k = k
        self.space = gym.spaces.Box(0, 255, (channels * k, height, width), np.uint8)
        self._frames: deque[np.ndarray] = deque(maxlen=k)

    def reset(self, frame: np.ndarray) -> np.ndarray:
        """Fill the stack with the first frame of an episode.

        :param frame: ``(H, W, channels)`` uint8 frame
        :return: the ``(channels * k, H, W)`` stack
        """
        self._frames.clear()
        self._frames.extend([frame] * self.k)
        return self.observation()

    def push(self, frame: np.ndarray) -> np.ndarray:
        """Append a frame, dropping the oldest.

        :param frame: ``(H, W, channels)`` uint8 frame
        :return: the ``(channels * k, H, W)`` stack
        """
        self._frames.append(frame)
        return self.observation()

    def observation(self) -> np.ndarray:
        """:return: a new ``(channels * k, H, W)`` array, oldest frame first"""
        return np.concatenate([f.transpose(2, 0, 1) for f in self._frames], axis=0)

    @property
    def latest(self) -> np.ndarray:
        """:return: the newest ``(H, W, channels)`` frame (what ``render()`` shows)"""
        return self._frames[-1]
