"""CARLA env. No CARLA server runs here, so the env's client-side code runs against a fake ``carla``
module (the server side: world, actors, sensors); the real client is checked up to the network
call; the test against a real server is marked ``carla`` and skips when none answers."""

from __future__ import annotations

import socket
import sys
import time
import types

import gymnasium as gym
import numpy as np
import pytest

import sb3_rap.envs  # noqa: F401  (registers the ids)
from conftest import check_env_strictly
from sb3_rap.envs.carla import WEATHERS, CarlaEnv, CarlaUnavailableError


class Vector:
    def __init__(self, x=0.0, y=0.0, z=0.0):
        self.x, self.y, self.z = x, y, z


class Rotation:
    def __init__(self, pitch=0.0, yaw=0.0, roll=0.0):
        self.pitch, self.yaw, self.roll = pitch, yaw, roll


class Transform:
    def __init__(self, location=None, rotation=None):
        self.location, self.rotation = location or Vector(), rotation or Rotation()

    def get_forward_vector(self):
        return Vector(1.0, 0.0, 0.0)  # the fake road runs along x


class VehicleControl:
    def __init__(self, throttle=0.0, steer=0.0, brake=0.0):
        self.throttle, self.steer, self.brake = throttle, steer, brake


class Attribute:
    def __init__(self, value):
        self.value = value

    def as_int(self):
        return int(self.value)


class Blueprint:
    def __init__(self, blueprint_id, **attributes):
        self.id, self.attributes = blueprint_id, {k: Attribute(v) for k, v in attributes.items()}

    def set_attribute(self, key, value):
        self.attributes[key] = Attribute(value)

    def has_attribute(self, key):
        return key in self.attributes

    def get_attribute(self, key):
        return self.attributes[key]


class Actor:
    def __init__(self, world, blueprint, transform, parent=None):
        self.world, self.blueprint, self.transform, self.parent = world, blueprint, transform, parent
        self.callback, self.control, self.autopilot = None, VehicleControl(), False
        world.alive.append(self)

    def destroy(self):
        self.world.alive.remove(self)

    # vehicle side
    def apply_control(self, control):
        self.control = control

    def set_autopilot(self, enabled, port):
        self.autopilot = enabled

    def get_velocity(self):
        return Vector(20.0 * self.control.throttle, 0.0, 0.0)

    def get_location(self):
        return self.transform.location

    # sensor side
    def listen(self, callback):
        self.callback = callback

    @property
    def is_listening(self):
        return self.callback is not None

    def stop(self):
        self.callback = None


class Settings:
    synchronous_mode, fixed_delta_seconds = False, None


class Map:
    name = "Carla/Maps/Town04"

    def get_spawn_points(self):
        return [Transform(Vector(10.0 * i, 0.0, 0.3)) for i in range(40)]

    def get_waypoint(self, location):
        return types.SimpleNamespace(transform=Transform(location))


class World:
    """The server: ticks frames, delivers camera images and collision events to the listeners."""

    def __init__(self):
        self.alive, self.frame, self.settings, self.weather = [], 0, Settings(), None
        self.collision_at = {}  # frame -> impulse vector of a collision the ego car suffers then

    def get_map(self):
        return Map()

    def get_settings(self):
        copy = Settings()
        copy.synchronous_mode = self.settings.synchronous_mode
        copy.fixed_delta_seconds = self.settings.fixed_delta_seconds
        return copy

    def apply_settings(self, settings):
        self.settings = settings

    def set_weather(self, weather):
        self.weather = weather

    def get_blueprint_library(self):
        blueprints = [
            Blueprint("vehicle.tesla.model3", number_of_wheels=4),
            Blueprint("vehicle.audi.tt", number_of_wheels=4),
            Blueprint("vehicle.yamaha.yzf", number_of_wheels=2),
            Blueprint("sensor.camera.rgb", image_size_x=800, image_size_y=600, fov=90),
            Blueprint("sensor.other.collision"),
        ]
        return types.SimpleNamespace(
            find=lambda name: next(b for b in blueprints if b.id == name),
            filter=lambda pattern: [b for b in blueprints if b.id.startswith(pattern.rstrip("*"))],
        )

    def try_spawn_actor(self, blueprint, transform):
        taken = any(a.parent is None and a.transform.location.x == transform.location.x for a in self.alive)
        return None if taken else Actor(self, blueprint, transform)

    def spawn_actor(self, blueprint, transform, attach_to=None):
        return Actor(self, blueprint, transform, parent=attach_to)

    def tick(self):
        self.frame += 1
        for actor in list(self.alive):
            if actor.callback is None:
                continue
            if actor.blueprint.id == "sensor.camera.rgb":
                width = int(actor.blueprint.get_attribute("image_size_x").value)
                height = int(actor.blueprint.get_attribute("image_size_y").value)
                yaw = int(actor.transform.rotation.yaw)
                shade = (sum(map(ord, self.weather)) + 37 * self.frame + yaw) % 256
                pixels = np.random.default_rng(shade).integers(0, 256, (height, width, 4), dtype=np.uint8)
                actor.callback(
                    types.SimpleNamespace(
                        frame=self.frame, width=width, height=height, raw_data=pixels.tobytes()
                    )
                )
            elif self.frame in self.collision_at:
                impulse = self.collision_at[self.frame]
                actor.callback(types.SimpleNamespace(frame=self.frame, normal_impulse=impulse))
        return self.frame


class Client:
    world = None  # set by the fixture: the one server

    def __init__(self, host, port):
        self.host, self.port = host, port

    def set_timeout(self, seconds):
        self.timeout = seconds

    def get_world(self):
        return Client.world

    def load_world(self, town):
        raise AssertionError("the fake server already runs Town04")

    def get_trafficmanager(self, port):
        return types.SimpleNamespace(
            set_synchronous_mode=lambda on: setattr(Client.world, "tm_sync", on), get_port=lambda: port
        )


def fake_carla_module(world):
    Client.world = world
    weather = types.SimpleNamespace(**{name: name for name in WEATHERS})
    return types.SimpleNamespace(
        Client=Client,
        Location=Vector,
        Rotation=Rotation,
        Transform=Transform,
        VehicleControl=VehicleControl,
        WeatherParameters=weather,
    )


@pytest.fixture
def listening_port():
    """A port something listens on (the env checks that before the client connects)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    yield server.getsockname()[1]
    server.close()


@pytest.fixture
def world(monkeypatch):
    world = World()
    monkeypatch.setitem(sys.modules, "carla", fake_carla_module(world))
    return world


def make(port, **kwargs):
    return CarlaEnv(host="127.0.0.1", port=port, **kwargs)


def test_registered_env_passes_both_checkers_against_the_fake_server(world, listening_port):
    env = gym.make("CARLA-Town04-v0", host="127.0.0.1", port=listening_port)
    check_env_strictly(env)
    assert env.observation_space.shape == (9, 84, 420)
    assert env.get_wrapper_attr("action_repeat") == 8
    env.close()


def test_five_cameras_side_by_side_and_frames_change(world, listening_port):
    env = make(listening_port, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    cameras = [a for a in world.alive if a.blueprint.id == "sensor.camera.rgb"]
    assert sorted(c.transform.rotation.yaw for c in cameras) == [-120, -60, 0, 60, 120]
    assert all(c.blueprint.get_attribute("fov").value == "60.0" for c in cameras)
    assert world.settings.synchronous_mode and world.settings.fixed_delta_seconds == 0.05
    nxt, *_ = env.step(np.zeros(2))
    assert env.render().shape == (84, 420, 3) and not np.array_equal(nxt[-3:], obs[-3:])
    assert world.frame == 1 + 8  # the reset frame, then one action repeated for 8 frames
    assert sum(a.autopilot for a in world.alive) == 20  # other traffic


def test_reward_is_progress_minus_collision_and_steering_penalties(world, listening_port):
    env = make(listening_port)
    env.reset(seed=0)
    world.collision_at = {world.frame + 3: Vector(3.0, 4.0, 0.0)}  # impulse 5 N s during the step
    _, reward, terminated, truncated, info = env.step(np.array([0.5, -0.25]))
    progress = 8 * 20.0 * 0.5 * 0.05  # 8 frames at 10 m/s along the road
    assert info["progress"] == pytest.approx(progress) and info["collision_impulse"] == pytest.approx(5.0)
    assert reward == pytest.approx(progress - 1e-4 * 5.0 - 8 * 0.25)
    assert not terminated and not truncated
    env.step(np.array([-1.0, 0.0]))
    ego = next(a for a in world.alive if a.blueprint.id == "vehicle.tesla.model3")
    assert (ego.control.throttle, ego.control.brake) == (0.0, 1.0)


def test_episode_is_1000_frames(world, listening_port):
    env = make(listening_port, image_size=16, num_vehicles=0)
    env.reset(seed=0)
    truncations = [env.step(np.zeros(2))[3] for _ in range(125)]
    assert truncations == [False] * 124 + [True]


def test_weather_is_drawn_per_episode_seeded_and_split(world, listening_port):
    def weathers(split, seed):
        env = make(listening_port, image_size=16, num_vehicles=0, split=split)
        drawn = [env.reset(seed=seed)[1]["weather"]] + [env.reset()[1]["weather"] for _ in range(5)]
        assert world.weather == drawn[-1]
        env.close()
        return drawn

    train = weathers("train", 0)
    assert len(set(train)) > 1 and train == weathers("train", 0)
    assert train != weathers("eval", 0)


def test_close_destroys_actors_and_restores_the_server(world, listening_port):
    env = make(listening_port)
    env.reset(seed=0)
    env.reset()  # the first episode's actors are destroyed here
    assert len(world.alive) == 1 + 5 + 1 + 20
    env.close()
    env.close()
    assert world.alive == [] and not world.settings.synchronous_mode and world.tm_sync is False


def test_missing_client_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "carla", None)
    with pytest.raises(CarlaUnavailableError, match=r"pip install carla==0\.9\.16"):
        CarlaEnv()


def test_no_server_fails_fast_with_a_clear_error(world):
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    closed.close()  # nothing listens on this port now
    start = time.perf_counter()
    with pytest.raises(CarlaUnavailableError, match="no CARLA server at 127.0.0.1.*start a CARLA 0.9.16"):
        make(port)
    assert time.perf_counter() - start < 2.0


def test_real_client_times_out_with_a_clear_error(listening_port):
    """The real client connects to something that is not a CARLA server and gives up after the time-out."""
    pytest.importorskip("carla", reason="the optional CARLA client is not installed (carla==0.9.16)")
    start = time.perf_counter()
    with pytest.raises(CarlaUnavailableError, match="did not answer within 0.3 s"):
        make(listening_port, timeout=0.3)
    assert time.perf_counter() - start < 5.0


@pytest.mark.carla
def test_against_a_real_server():
    try:
        env = CarlaEnv(timeout=5.0, image_size=32, num_vehicles=5)
    except CarlaUnavailableError as exc:
        pytest.skip(f"no CARLA server: {exc}")
    try:
        obs, info = env.reset(seed=0)
        assert obs.shape == (9, 32, 160) and info["weather"] in WEATHERS
        for _ in range(3):
            obs, reward, _, _, _ = env.step(np.array([1.0, 0.0]))
        assert obs.std() > 5 and np.isfinite(reward)
    finally:
        env.close()
