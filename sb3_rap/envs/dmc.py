"""DeepMind Control Suite from pixels with distracting backgrounds (paper Sec. 6, App. C.1).

One agent step repeats the action for ``action_repeat`` suite control steps ("frames"), sums their
rewards and renders once. Episodes last ``episode_frames`` frames and end by truncation.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from sb3_rap.envs.backgrounds import composite, make_background
from sb3_rap.envs.pixel_env import PixelEnv
from sb3_rap.envs.rendering import gl_backend_error, set_default_gl_backend
from sb3_rap.validation import DMC_RULES, check_call, check_id_kwargs

# Table 3 of the paper; other tasks default to DEFAULT_ACTION_REPEAT.
ACTION_REPEAT = {
    ("cartpole", "swingup"): 8,
    ("cheetah", "run"): 4,
    ("finger", "spin"): 2,
    ("walker", "walk"): 2,
}
PAPER_TASKS = tuple(ACTION_REPEAT)
DEFAULT_ACTION_REPEAT = 2


def _load_suite():
    set_default_gl_backend()
    try:
        from dm_control import suite
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] == "dm_control":
            raise ModuleNotFoundError("DMC envs need dm_control: pip install 'sb3-rap[dmc]'") from exc
        raise gl_backend_error(exc) from exc
    except Exception as exc:  # the OpenGL backend is chosen and loaded at import time
        raise gl_backend_error(exc) from exc
    return suite


class DMCEnv(PixelEnv):
    """A dm_control suite task seen through one camera, optionally with a distracting background.

    :param domain: suite domain, e.g. ``"cheetah"``
    :param task: suite task, e.g. ``"run"``
    :param background: ``"none"`` (original), ``"natural"`` (real video), ``"noise"`` or ``"color"``
    :param split: ``"train"`` or ``"eval"``: disjoint footage / distinct random streams
    :param image_size: rendered frames are ``image_size x image_size``
    :param frame_stack: number of stacked frames in an observation
    :param action_repeat: frames per agent step; ``None`` for Table 3's value (2 for other tasks)
    :param episode_frames: episode length in frames (also ends at the suite's own time limit)
    :param camera_id: render camera; ``None`` for 2 on quadruped, else 0 (as DBC and DrQ)
    :param fast_render: disable shadows and multisampling (~6x faster on CPU; not paper-faithful)
    :param video_dir: footage for ``natural``; ``None`` for ``$SB3_RAP_VIDEO_DIR`` or packaged clips
    :param max_frames: at most this many video frames per clip and split
    :param max_videos: use only the first this many clips (by name)
    :param render_mode: ``None`` or ``"rgb_array"`` (the newest observed frame)
    :param id_kwargs: the arguments a registered id fixes (set by the registration, refused if contradicted)
    """

    argument_rules = DMC_RULES

    def __init__(
        self,
        domain: str,
        task: str,
        background: str = "none",
        split: str = "train",
        image_size: int = 84,
        frame_stack: int = 3,
        action_repeat: int | None = None,
        episode_frames: int = 1000,
        camera_id: int | None = None,
        fast_render: bool = False,
        video_dir: str | os.PathLike | None = None,
        max_frames: int = 1000,
        max_videos: int | None = None,
        render_mode: str | None = None,
        id_kwargs: dict[str, Any] | None = None,
    ):
        check_call(DMCEnv, self, locals())
        check_id_kwargs(type(self).__name__, id_kwargs, locals())
        suite = _load_suite()
        if (domain, task) not in suite.ALL_TASKS:
            raise ValueError(
                f"unknown dm_control task {domain}-{task}; choose from "
                + ", ".join(f"{d}-{t}" for d, t in suite.ALL_TASKS)
            )
        self.domain = domain
        self.task = task
        self.background_kind = background
        self.image_size = image_size
        self.episode_frames = episode_frames
        if action_repeat is None:
            action_repeat = ACTION_REPEAT.get((domain, task), DEFAULT_ACTION_REPEAT)
        self.camera_id = camera_id if camera_id is not None else (2 if domain == "quadruped" else 0)

        self._env = suite.load(domain, task)
        if fast_render:  # before the first render, which creates the GL context
            self._env.physics.model.vis.quality.shadowsize = 0
            self._env.physics.model.vis.quality.offsamples = 0
        self._background = make_background(background, split, image_size, video_dir, max_frames, max_videos)
        spec = self._env.action_spec()
        self._action_low, self._action_high = spec.minimum, spec.maximum
        self._set_up(
            split=split,
            render_mode=render_mode,
            frame_stack=frame_stack,
            frame_shape=(image_size, image_size),
            action_shape=spec.shape,
            action_repeat=action_repeat,
            max_episode_steps=self.steps_of(episode_frames, action_repeat),
            render_fps=self.fps_of(self._env.control_timestep(), action_repeat),
        )
        self._background_name, self._frames, self._closed = background, 0, False
        try:
            self._env.reset()
            self._env.physics.render(image_size, image_size, camera_id=self.camera_id)
        except Exception as exc:  # the GL context is created on the first render
            raise gl_backend_error(exc) from exc

    def _observe(self) -> np.ndarray:
        frame = self._env.physics.render(self.image_size, self.image_size, camera_id=self.camera_id)
        if self._background is not None:
            frame = composite(frame, self._background.next(self._rng))
        return frame

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: new initial state, new background clip / colour.

        :param seed: seeds the task's initial states and the distraction stream
        :param options: unused
        :return: ``(observation, info)``
        """
        super().reset(seed=seed)
        task_seed = self._reseed(seed)
        if task_seed is not None:
            self._env.task.random.seed(task_seed)
        self._env.reset()
        self._frames = 0
        if self._background is not None:
            self._background_name = self._background.reset(self._rng)
        return self._stack.reset(self._observe()), {"background": self._background_name}

    def step(self, action: np.ndarray):
        """Repeat ``action`` for ``action_repeat`` frames, summing the rewards.

        :param action: in ``[-1, 1]``, rescaled to the task's action bounds
        :return: ``(observation, reward, terminated, truncated, info)``
        """
        action = self.rescale(action, self._action_low, self._action_high)
        reward = 0.0
        for _ in range(self.action_repeat):
            time_step = self._env.step(action)
            reward += time_step.reward or 0.0
            self._frames += 1
            if time_step.last():
                break
        terminated = time_step.last() and time_step.discount == 0.0
        truncated = not terminated and (time_step.last() or self._frames >= self.episode_frames)
        obs = self._stack.push(self._observe())
        return obs, float(reward), terminated, truncated, {"background": self._background_name}

    @property
    def physics(self):
        """The dm_control physics (for inspection; stepping it bypasses the env)."""
        return self._env.physics

    def close(self):
        """Free the physics and its rendering contexts; the env cannot be used afterwards."""
        if not self._closed:
            self._closed = True
            self._env.physics.free()
