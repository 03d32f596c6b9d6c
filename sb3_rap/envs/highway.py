"""2D highway driving from pixels (paper App. D.2), on highway-env: 4 lanes, 50 other vehicles,
600 agent steps, continuous acceleration and steering, a top-down RGB view centred ahead of the ego car.

Reward per step: metres driven along the road times ``distance_scale``, minus ``collision_penalty``
when the ego car crashes or leaves the road (both end the episode).
"""

from __future__ import annotations

import numpy as np

from sb3_rap.envs.pixel_env import PixelEnv
from sb3_rap.validation import HIGHWAY_RULES, check_call

VIEW_METRES = 50.0  # road length shown across the image


class HighwayPixelsEnv(PixelEnv):
    """highway-env's highway seen from above.

    :param image_size: rendered frames are ``image_size x image_size``
    :param frame_stack: number of stacked frames in an observation
    :param lanes: number of lanes
    :param vehicles: number of other vehicles
    :param episode_steps: episode length in agent steps (ends by truncation)
    :param policy_frequency: agent steps per simulated second
    :param simulation_frequency: simulation steps per simulated second
    :param distance_scale: reward per metre driven along the road
    :param collision_penalty: subtracted on a crash or when leaving the road
    :param split: accepted for a uniform interface; the highway has no distraction, both splits are equal
    :param render_mode: ``None`` or ``"rgb_array"`` (the newest observed frame)
    """

    argument_rules = HIGHWAY_RULES

    def __init__(
        self,
        image_size: int = 84,
        frame_stack: int = 3,
        lanes: int = 4,
        vehicles: int = 50,
        episode_steps: int = 600,
        policy_frequency: int = 5,
        simulation_frequency: int = 5,
        distance_scale: float = 0.1,
        collision_penalty: float = 10.0,
        split: str = "train",
        render_mode: str | None = None,
    ):
        check_call(HighwayPixelsEnv, self, locals())
        try:
            from highway_env.envs.highway_env import HighwayEnvFast
        except ModuleNotFoundError as exc:
            raise ModuleNotFoundError(
                "the highway env needs highway-env: pip install 'sb3-rap[highway]'"
            ) from exc
        self.distance_scale, self.collision_penalty = distance_scale, collision_penalty
        # highway-env's fast variant: only the ego car's collisions are checked (the others' are O(n^2)).
        self._env = HighwayEnvFast(
            render_mode="rgb_array",
            config={
                "action": {"type": "ContinuousAction"},
                "lanes_count": lanes,
                "vehicles_count": vehicles,
                "duration": episode_steps / policy_frequency,  # seconds
                "policy_frequency": policy_frequency,
                "simulation_frequency": simulation_frequency,
                "offroad_terminal": True,
                "screen_width": image_size,
                "screen_height": image_size,
                "scaling": image_size / VIEW_METRES,
                "centering_position": [0.3, 0.5],
            },
        )
        self._set_up(
            split=split,
            render_mode=render_mode,
            frame_stack=frame_stack,
            frame_shape=(image_size, image_size),
            action_shape=(2,),
            action_repeat=1,
            max_episode_steps=episode_steps,
            render_fps=policy_frequency,
        )
        self._x = 0.0

    def _observe(self) -> np.ndarray:
        frame = self._env.render()
        return np.ascontiguousarray(frame)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode with a new traffic draw.

        :param seed: seeds the traffic
        :param options: unused
        :return: ``(observation, info)``
        """
        super().reset(seed=seed)
        self._env.reset(seed=None if seed is None else int(self.np_random.integers(2**31)))
        self._x = float(self._env.vehicle.position[0])
        frame = self._observe()
        if frame.max() == 0:
            raise RuntimeError(
                "highway-env rendered an all-black frame: SDL has no working video driver "
                "(SDL_VIDEODRIVER=dummy gives black frames). Unset SDL_VIDEODRIVER, or set it to 'offscreen'."
            )
        return self._stack.reset(frame), {}

    def step(self, action: np.ndarray):
        """One decision step (``simulation_frequency / policy_frequency`` simulation steps).

        :param action: ``[acceleration, steering]`` in ``[-1, 1]``
        :return: ``(observation, reward, terminated, truncated, info)``
        """
        _, _, terminated, truncated, info = self._env.step(np.clip(action, -1.0, 1.0).astype(np.float32))
        x = float(self._env.vehicle.position[0])  # the road runs along x
        reward = self.distance_scale * (x - self._x) - self.collision_penalty * float(terminated)
        self._x = x
        info = {"crashed": bool(info["crashed"]), "speed": float(info["speed"])}
        truncated = bool(truncated) and not terminated
        return self._stack.push(self._observe()), reward, bool(terminated), truncated, info

    def close(self):
        """Close highway-env's viewer."""
        self._env.close()
