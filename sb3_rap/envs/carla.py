"""CARLA highway driving (paper Sec. 6, App. C.2) as a Gymnasium env around a running CARLA server.

Town04, five 84x84 cameras of 60 degrees (a 300-degree view) side by side as one 84x420 image,
weather drawn per episode, action repeat 8, 1000-frame episodes. Reward per simulator frame, after DBC:
metres of progress along the road minus ``collision_penalty`` x collision impulse minus
``steer_penalty`` x |steer|. The client (``pip install carla==0.9.16``, the ``sb3-rap[carla]`` extra)
and a server of the same version are needed; without either, construction fails at once with a
:class:`CarlaUnavailableError` saying what to start or install.
"""

from __future__ import annotations

import importlib
import math
import queue
import socket
from typing import Any

import numpy as np

from sb3_rap.envs.pixel_env import PixelEnv
from sb3_rap.validation import CARLA_RULES, check_call, check_id_kwargs

CAMERA_YAWS = (-120.0, -60.0, 0.0, 60.0, 120.0)  # left to right, degrees (CARLA yaw turns clockwise)
WEATHERS = (
    "ClearNoon",
    "CloudyNoon",
    "WetNoon",
    "WetCloudyNoon",
    "MidRainyNoon",
    "HardRainNoon",
    "SoftRainNoon",
    "ClearSunset",
    "CloudySunset",
    "WetSunset",
    "WetCloudySunset",
    "MidRainSunset",
    "HardRainSunset",
    "SoftRainSunset",
)
SENSOR_TIMEOUT_S = 10.0


class CarlaUnavailableError(RuntimeError):
    """No CARLA client library, or no CARLA server answering."""


def _import_carla():
    try:
        return importlib.import_module("carla")
    except ImportError as exc:
        raise CarlaUnavailableError(
            "the CARLA env needs the CARLA client: pip install carla==0.9.16 (or 'sb3-rap[carla]'), "
            "matching the server's version"
        ) from exc


class CarlaEnv(PixelEnv):
    """Drive an ego car along a CARLA highway from five cameras.

    :param host: CARLA server host
    :param port: CARLA server RPC port
    :param timeout: seconds to wait for the server (connection and each request)
    :param town: map to load
    :param image_size: each camera gives ``image_size x image_size``
    :param fov: horizontal field of view of each camera, degrees
    :param frame_stack: number of stacked frames in an observation
    :param action_repeat: simulator frames per agent step
    :param episode_frames: episode length in simulator frames (ends by truncation)
    :param frame_seconds: simulated seconds per frame (synchronous mode)
    :param num_vehicles: other vehicles, driven by CARLA's traffic manager
    :param collision_penalty: weight of the collision impulse (N s) in the reward
    :param steer_penalty: weight of |steer| in the reward
    :param split: ``"train"`` or ``"eval"``: distinct random streams for the weather
    :param traffic_manager_port: port of CARLA's traffic manager
    :param render_mode: ``None`` or ``"rgb_array"`` (the newest observed frame)
    :param id_kwargs: the arguments a registered id fixes (set by the registration, refused if contradicted)
    """

    argument_rules = CARLA_RULES

    def __init__(
        self,
        host: str = "localhost",
        port: int = 2000,
        timeout: float = 10.0,
        town: str = "Town04",
        image_size: int = 84,
        fov: float = 60.0,
        frame_stack: int = 3,
        action_repeat: int = 8,
        episode_frames: int = 1000,
        frame_seconds: float = 0.05,
        num_vehicles: int = 20,
        collision_penalty: float = 1e-4,
        steer_penalty: float = 1.0,
        split: str = "train",
        traffic_manager_port: int = 8000,
        render_mode: str | None = None,
        id_kwargs: dict[str, Any] | None = None,
    ):
        check_call(CarlaEnv, self, locals())
        check_id_kwargs(type(self).__name__, id_kwargs, locals())
        self.image_size = image_size
        self.fov = fov
        self.num_vehicles = num_vehicles
        self.episode_frames = episode_frames
        self.frame_seconds = frame_seconds
        self.collision_penalty = collision_penalty
        self.steer_penalty = steer_penalty
        self._set_up(  # actions: [throttle (+) / brake (-), steer]
            split=split,
            render_mode=render_mode,
            frame_stack=frame_stack,
            frame_shape=(image_size, image_size * len(CAMERA_YAWS)),
            action_shape=(2,),
            action_repeat=action_repeat,
            max_episode_steps=self.steps_of(episode_frames, action_repeat),
            render_fps=self.fps_of(frame_seconds, action_repeat),
        )
        self._sensors: list = []
        self._vehicles: list = []
        self._world: Any = None  # a carla.World; None once closed

        self._carla = _import_carla()
        self._client, world = self._connect(host, port, timeout, town)
        self._traffic_manager = self._client.get_trafficmanager(traffic_manager_port)
        self._original_settings = world.get_settings()
        settings = world.get_settings()
        settings.synchronous_mode = True  # the server waits for tick(): one frame per call
        settings.fixed_delta_seconds = frame_seconds
        world.apply_settings(settings)
        self._traffic_manager.set_synchronous_mode(True)
        self._world, self._map = world, world.get_map()

    def _connect(self, host: str, port: int, timeout: float, town: str):
        how = (
            f"start a CARLA 0.9.16 server (e.g. ./CarlaUE4.sh -RenderOffScreen -carla-rpc-port={port}) "
            "or pass host= / port= of a running one"
        )
        try:  # nothing listening fails here at once, instead of after the client's time-out
            socket.create_connection((host, port), timeout=min(timeout, 2.0)).close()
        except OSError as exc:
            raise CarlaUnavailableError(f"no CARLA server at {host}:{port} ({exc}): {how}") from exc
        client = self._carla.Client(host, port)
        client.set_timeout(timeout)
        try:
            world = client.get_world()
            if not world.get_map().name.endswith(town):
                world = client.load_world(town)
        except RuntimeError as exc:  # the client's time-out
            raise CarlaUnavailableError(
                f"the CARLA server at {host}:{port} did not answer within {timeout} s ({exc}): {how}"
            ) from exc
        return client, world

    def _spawn_episode(self) -> None:
        carla, world, rng = self._carla, self._world, self._rng
        assert rng is not None  # reset drew it
        library = world.get_blueprint_library()
        spawn_points = list(self._map.get_spawn_points())
        order = rng.permutation(len(spawn_points))
        ego_bp = library.find("vehicle.tesla.model3")
        # a carla.Vehicle (the untyped client's), or None when every spawn point is taken
        self._ego: Any = next(
            filter(None, (world.try_spawn_actor(ego_bp, spawn_points[i]) for i in order)), None
        )
        if self._ego is None:
            raise RuntimeError("CARLA: no free spawn point for the ego vehicle")
        self._vehicles.append(self._ego)
        camera_bp = library.find("sensor.camera.rgb")
        camera_bp.set_attribute("image_size_x", str(self.image_size))
        camera_bp.set_attribute("image_size_y", str(self.image_size))
        camera_bp.set_attribute("fov", str(self.fov))
        self._camera_queues = []
        for yaw in CAMERA_YAWS:
            mount = carla.Transform(carla.Location(x=0.8, z=1.7), carla.Rotation(yaw=yaw))
            self._camera_queues.append(self._spawn_sensor(camera_bp, mount))
        self._collisions = self._spawn_sensor(library.find("sensor.other.collision"), carla.Transform())
        car_bps = [
            bp
            for bp in library.filter("vehicle.*")
            if bp.has_attribute("number_of_wheels") and bp.get_attribute("number_of_wheels").as_int() == 4
        ]
        for i in order[1 : self.num_vehicles + 1]:
            other = world.try_spawn_actor(car_bps[rng.integers(len(car_bps))], spawn_points[i])
            if other is not None:
                other.set_autopilot(True, self._traffic_manager.get_port())
                self._vehicles.append(other)

    def _spawn_sensor(self, blueprint, transform) -> queue.Queue:
        """Attach a sensor to the ego car; its measurements (delivered on CARLA's thread) go to a queue."""
        sensor = self._world.spawn_actor(blueprint, transform, attach_to=self._ego)
        self._sensors.append(sensor)
        measurements: queue.Queue = queue.Queue()
        sensor.listen(measurements.put)
        return measurements

    def _destroy_actors(self) -> None:
        for sensor in self._sensors:
            sensor.stop()
            sensor.destroy()
        for vehicle in self._vehicles:
            vehicle.destroy()
        self._sensors, self._vehicles = [], []

    def _tick(self) -> tuple[np.ndarray, float, float]:
        """Advance one frame.

        :return: the 5-camera image of that frame, metres of progress along the road, collision impulse
        """
        frame_id = self._world.tick()
        images = []
        for camera_queue in self._camera_queues:
            image = camera_queue.get(timeout=SENSOR_TIMEOUT_S)
            while image.frame < frame_id:  # skip images of earlier frames
                image = camera_queue.get(timeout=SENSOR_TIMEOUT_S)
            bgra = np.frombuffer(image.raw_data, np.uint8).reshape(image.height, image.width, 4)
            images.append(bgra[:, :, 2::-1])
        impulse = 0.0
        while not self._collisions.empty():  # events so far (a late one counts in the next frame)
            normal = self._collisions.get_nowait().normal_impulse
            impulse += math.sqrt(normal.x**2 + normal.y**2 + normal.z**2)
        velocity = self._ego.get_velocity()
        forward = self._map.get_waypoint(self._ego.get_location()).transform.get_forward_vector()
        progress = (velocity.x * forward.x + velocity.y * forward.y) * self.frame_seconds
        return np.concatenate(images, axis=1), progress, impulse

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """New episode: old actors destroyed, weather drawn, ego car, cameras and traffic spawned.

        :param seed: seeds the weather, spawn points and traffic models drawn by this env
        :param options: unused
        :return: ``(observation, info)`` with ``info["weather"]``
        """
        super().reset(seed=seed)
        self._reseed(seed, simulator_seed=False)
        assert self._rng is not None  # _reseed drew it
        self._destroy_actors()
        self._weather = WEATHERS[self._rng.integers(len(WEATHERS))]
        self._world.set_weather(getattr(self._carla.WeatherParameters, self._weather))
        self._spawn_episode()
        image, _, _ = self._tick()
        self._frames = 0
        return self._stack.reset(image), {"weather": self._weather}

    def step(self, action: np.ndarray):
        """Apply ``[throttle/brake, steer]`` for ``action_repeat`` frames, summing the rewards.

        :param action: in ``[-1, 1]``; positive first component is throttle, negative is brake
        :return: ``(observation, reward, terminated, truncated, info)``
        """
        pedal, steer = (float(a) for a in np.clip(action, -1.0, 1.0))
        self._ego.apply_control(
            self._carla.VehicleControl(throttle=max(pedal, 0.0), brake=max(-pedal, 0.0), steer=steer)
        )
        reward, progress, impulse = 0.0, 0.0, 0.0
        for _ in range(self.action_repeat):
            image, frame_progress, frame_impulse = self._tick()
            progress += frame_progress
            impulse += frame_impulse
            reward += (
                frame_progress - self.collision_penalty * frame_impulse - self.steer_penalty * abs(steer)
            )
            self._frames += 1
        info = {"weather": self._weather, "progress": progress, "collision_impulse": impulse}
        return self._stack.push(image), reward, False, self._frames >= self.episode_frames, info

    def close(self):
        """Destroy this env's actors and give the server back its original (asynchronous) settings."""
        if self._world is None:
            return
        self._destroy_actors()
        self._traffic_manager.set_synchronous_mode(False)
        self._world.apply_settings(self._original_settings)
        self._world = None
