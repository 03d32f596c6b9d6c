"""Robosuite Door and TwoArmPegInHole from pixels (paper Sec. 6): Panda arms, 20 Hz control,
500-step episodes, 128x128 images, shaped reward; ``distracted`` re-draws the scene's look per episode.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_rap.envs.pixel_env import PixelEnv
from sb3_rap.envs.rendering import gl_backend_error, set_default_gl_backend
from sb3_rap.validation import ROBOSUITE_RULES, check_call, check_id_kwargs

ROBOTS = {"Door": "Panda", "TwoArmPegInHole": ["Panda", "Panda"]}


class RobosuiteEnv(PixelEnv):
    """A robosuite manipulation task seen through one camera.

    :param task: ``"Door"`` or ``"TwoArmPegInHole"`` (other robosuite tasks work with ``robots=``)
    :param distracted: re-draw arm and table colours, lighting and camera pose at each episode start
    :param split: ``"train"`` or ``"eval"``: distinct random streams for the distraction
    :param image_size: camera images are ``image_size x image_size``
    :param frame_stack: number of stacked frames in an observation
    :param camera: robosuite camera name
    :param horizon: episode length in agent steps (ends by truncation)
    :param control_freq: control rate in Hz (one agent step per control step)
    :param reward_shaping: robosuite's dense (shaped) reward
    :param robots: robot(s) for robosuite; ``None`` for Panda arm(s)
    :param render_mode: ``None`` or ``"rgb_array"`` (the newest observed frame)
    :param id_kwargs: the arguments a registered id fixes (set by the registration, refused if contradicted)
    """

    argument_rules = ROBOSUITE_RULES

    def __init__(
        self,
        task: str = "Door",
        distracted: bool = False,
        split: str = "train",
        image_size: int = 128,
        frame_stack: int = 3,
        camera: str = "agentview",
        horizon: int = 500,
        control_freq: int = 20,
        reward_shaping: bool = True,
        robots: str | list[str] | None = None,
        render_mode: str | None = None,
        id_kwargs: dict[str, Any] | None = None,
    ):
        check_call(RobosuiteEnv, self, locals())
        check_id_kwargs(type(self).__name__, id_kwargs, locals())
        set_default_gl_backend()
        try:
            import mujoco
            import robosuite
        except ModuleNotFoundError as exc:
            raise ModuleNotFoundError(
                "Robosuite envs need robosuite: pip install 'sb3-rap[robosuite]'"
            ) from exc
        except Exception as exc:  # robosuite loads the OpenGL backend at import time
            raise gl_backend_error(exc) from exc
        from sb3_rap.envs.robosuite_randomization import SceneRandomizer

        self.task = task
        self.distracted = distracted
        self.image_size = image_size
        self.camera = camera
        self.horizon = horizon
        try:
            # Images are rendered by this class, not by robosuite's observables; no hard reset keeps
            # resets fast (the scene is re-drawn in place instead).
            self._env = robosuite.make(
                task,
                robots=robots or ROBOTS.get(task, "Panda"),
                has_renderer=False,
                has_offscreen_renderer=True,
                use_camera_obs=False,
                use_object_obs=False,
                control_freq=control_freq,
                horizon=horizon,
                ignore_done=True,
                hard_reset=False,
                reward_shaping=reward_shaping,
            )
        except (RuntimeError, ImportError, mujoco.FatalError) as exc:  # the GL context is made here
            raise gl_backend_error(exc) from exc
        self._randomizer = SceneRandomizer(self._env.sim.model._model, camera) if distracted else None
        low, high = self._env.action_spec
        self._action_low, self._action_high = low, high
        self._set_up(
            split=split,
            render_mode=render_mode,
            frame_stack=frame_stack,
            frame_shape=(image_size, image_size),
            action_shape=low.shape,
            action_repeat=1,
            max_episode_steps=horizon,
            render_fps=control_freq,
        )
        self._t = 0

    def _observe(self) -> np.ndarray:
        # robosuite renders into whichever GL context is current; another renderer in this process
        # (dm_control, mujoco.Renderer, a second robosuite env) may have made its own current.
        self._env.sim._render_context_offscreen.gl_ctx.make_current()
        frame = self._env.sim.render(width=self.image_size, height=self.image_size, camera_name=self.camera)
        return np.ascontiguousarray(frame[::-1])  # OpenGL rows run bottom-up

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (and, if distracted, draw the scene's look for it).

        :param seed: seeds robosuite's initial states and the distraction stream
        :param options: unused
        :return: ``(observation, info)``
        """
        super().reset(seed=seed)
        task_seed = self._reseed(seed)
        if task_seed is not None:
            # robosuite's placement sampler and robots hold this generator: reseed it in place.
            self._env.rng.bit_generator.state = np.random.default_rng(task_seed).bit_generator.state
        self._env.reset()
        if self._randomizer is not None:
            assert self._rng is not None  # _reseed drew it
            self._randomizer.randomize(self._rng)
            self._env.sim.forward()
        self._t = 0
        return self._stack.reset(self._observe()), {}

    def step(self, action: np.ndarray):
        """One control step.

        :param action: in ``[-1, 1]``, rescaled to robosuite's action bounds
        :return: ``(observation, reward, terminated, truncated, info)``
        """
        action = self.rescale(action, self._action_low, self._action_high)
        _, reward, _, info = self._env.step(action)
        self._t += 1
        obs = self._stack.push(self._observe())
        return obs, float(reward), False, self._t >= self.horizon, info

    @property
    def sim(self):
        """The robosuite ``MjSim`` (for inspection)."""
        return self._env.sim

    def close(self):
        """Release the simulation and its renderer."""
        self._env.close()
