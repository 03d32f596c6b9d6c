"""Distracting backgrounds for DMC frames and the colour rule that finds background pixels.

DBC's protocol: a pixel of the rendered frame is background (the bluish sky and floor grid of the
suite) where blue dominates, ``B > G and B > R``; there the distraction is painted in. Each kind
draws its content from the env's distraction stream, so a seed fixes it and the split changes it.
"""

from __future__ import annotations

import os

import numpy as np

from sb3_rap.envs.videos import load_footage

BACKGROUNDS = ("none", "natural", "noise", "color")


def background_mask(frame: np.ndarray) -> np.ndarray:
    """:param frame: ``(H, W, 3)`` uint8 RGB render
    :return: ``(H, W)`` bool, True where the pixel is background"""
    red, green, blue = frame[..., 0], frame[..., 1], frame[..., 2]
    return (blue > green) & (blue > red)


def composite(frame: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Paint ``background`` where ``frame`` shows background.

    :param frame: ``(H, W, 3)`` uint8 RGB render
    :param background: ``(H, W)`` grayscale or ``(H, W, 3)`` RGB uint8 image
    :return: a new ``(H, W, 3)`` uint8 frame
    """
    if background.ndim == 2:
        background = background[..., None]
    return np.where(background_mask(frame)[..., None], background, frame)


class NaturalVideo:
    """Real footage (grayscale): a random clip and start frame per episode, one frame per agent step.

    :param footage: ``(name, (N, H, W) frames)`` per clip, from :func:`~sb3_rap.envs.videos.load_footage`
    """

    def __init__(self, footage: list[tuple[str, np.ndarray]]):
        self.footage = footage
        self._frames, self._t = footage[0][1], 0

    def reset(self, rng: np.random.Generator) -> str:
        """:param rng: the distraction stream
        :return: the clip name"""
        name, self._frames = self.footage[rng.integers(len(self.footage))]
        self._t = int(rng.integers(len(self._frames)))
        return name

    def next(self, rng: np.random.Generator) -> np.ndarray:
        """:param rng: the distraction stream (unused: the clip plays on)
        :return: the next ``(H, W)`` frame; the clip loops"""
        frame = self._frames[self._t % len(self._frames)]
        self._t += 1
        return frame


class Noise:
    """Fresh uniform RGB noise at every agent step.

    :param size: image side length
    """

    def __init__(self, size: int):
        self.size = size

    def reset(self, rng: np.random.Generator) -> str:
        """:param rng: the distraction stream
        :return: ``"noise"``"""
        return "noise"

    def next(self, rng: np.random.Generator) -> np.ndarray:
        """:param rng: the distraction stream
        :return: ``(H, W, 3)`` uint8 noise"""
        return rng.integers(0, 256, (self.size, self.size, 3), dtype=np.uint8)


class SolidColor:
    """One random RGB colour per episode.

    :param size: image side length
    """

    def __init__(self, size: int):
        self.size = size
        self._image = np.zeros((size, size, 3), np.uint8)

    def reset(self, rng: np.random.Generator) -> str:
        """:param rng: the distraction stream
        :return: ``"color#rrggbb"``"""
        rgb = rng.integers(0, 256, 3, dtype=np.uint8)
        self._image = np.broadcast_to(rgb, (self.size, self.size, 3))
        return "color#" + "".join(f"{c:02x}" for c in rgb)

    def next(self, rng: np.random.Generator) -> np.ndarray:
        """:param rng: the distraction stream (unused)
        :return: the episode's ``(H, W, 3)`` colour image"""
        return self._image


def make_background(
    kind: str,
    split: str,
    size: int,
    video_dir: str | os.PathLike | None = None,
    max_frames: int = 1000,
    max_videos: int | None = None,
):
    """Build a background source.

    :param kind: one of :data:`BACKGROUNDS`
    :param split: ``"train"`` or ``"eval"`` (selects the footage for ``natural``)
    :param size: image side length
    :param video_dir: footage folder for ``natural`` (see :mod:`sb3_rap.envs.videos`)
    :param max_frames: at most this many frames per clip and split
    :param max_videos: use only the first this many clips
    :return: ``None`` for ``"none"``, else an object with ``reset(rng) -> name`` and ``next(rng) -> image``
    """
    if kind not in BACKGROUNDS:
        raise ValueError(f"background must be one of {BACKGROUNDS}, got {kind!r}")
    if kind == "natural":
        return NaturalVideo(load_footage(split, size, video_dir, max_frames, max_videos))
    if kind == "noise":
        return Noise(size)
    if kind == "color":
        return SolidColor(size)
    return None
