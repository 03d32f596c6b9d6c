"""Every refused input: a ValueError (TypeError for a misspelt keyword) that names the argument, the value
and what is allowed, before any env, buffer or network is built; config files and command lines too."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sb3_rap.envs  # noqa: F401  (registers the ids)
from conftest import TINY_CNN_KWARGS, TinyImageEnv
from sb3_rap import DBCSAC, RAPSAC, DrQSAC, MICoSAC, PixelSAC, validation
from sb3_rap.cli import main as cli
from sb3_rap.envs.backgrounds import BACKGROUNDS
from sb3_rap.envs.carla import CarlaEnv
from sb3_rap.envs.highway import HighwayPixelsEnv
from sb3_rap.envs.robosuite import RobosuiteEnv
from sb3_rap.envs.splits import SPLITS
from sb3_rap.zoo import main as zoo

DMC = "DMC-cartpole-swingup-natural-v0"


def tiny(algo=RAPSAC, env=None, policy="CnnPolicy", **kwargs):
    policy_kwargs = {**TINY_CNN_KWARGS, **kwargs.pop("policy_kwargs", {})}
    params = dict(
        buffer_size=100, learning_starts=10, batch_size=8, device="cpu", policy_kwargs=policy_kwargs
    )
    return lambda: algo(policy, env or TinyImageEnv(), **{**params, **kwargs})


def encoder(**kwargs):
    return tiny(policy_kwargs=dict(features_extractor_kwargs={**dict(features_dim=8, channels=4), **kwargs}))


class FloatImages(TinyImageEnv):
    def __init__(self):
        super().__init__()
        self.observation_space = gym.spaces.Box(0.0, 1.0, (9, 16, 16), np.float32)

    def _obs(self):
        return super()._obs().astype(np.float32) / 255.0


class DictObservations(TinyImageEnv):
    def __init__(self):
        super().__init__()
        self.observation_space = gym.spaces.Dict(pixels=self.observation_space)


REFUSED = {
    # the 14 values, then the others
    "tau": (tiny(tau=-1), r"RAPSAC: tau must be a finite number in \[0, 1\], got -1"),
    "gamma": (tiny(gamma=2), r"gamma must be a finite number in \[0, 1\], got 2"),
    "batch_size=0": (tiny(batch_size=0), "batch_size must be an integer >= 1, got 0"),
    "buffer_size": (tiny(buffer_size=0), "buffer_size must be an integer >= 1, got 0"),
    "encoder_tau": (tiny(encoder_tau=2), r"encoder_tau must be a finite number in \[0, 1\], got 2"),
    "learning_starts": (tiny(learning_starts=-5), "learning_starts must be an integer >= 0, got -5"),
    "rap_coef": (tiny(rap_coef=-1), "rap_coef must be None or a finite number >= 0, got -1"),
    "dynamics_coef": (tiny(dynamics_coef=math.nan), "dynamics_coef must be a finite number >= 0, got nan"),
    "head_hidden": (tiny(head_hidden=0), "head_hidden must be an integer >= 1, got 0"),
    "mixed_precision": (
        tiny(mixed_precision="yes"),
        "mixed_precision must be True, False or 'auto', got 'yes'",
    ),
    "mico_weight": (
        tiny(MICoSAC, mico_weight=-1),
        "MICoSAC: mico_weight must be a finite number >= 0, got -1",
    ),
    "beta": (tiny(MICoSAC, beta=-0.5), "MICoSAC: beta must be a finite number >= 0, got -0.5"),
    "bisim_coef": (tiny(DBCSAC, bisim_coef=-1), "DBCSAC: bisim_coef must be a finite number >= 0, got -1"),
    "image_pad": (
        tiny(DrQSAC, image_pad=100),
        r"DrQSAC: image_pad must be an integer in \[0, 15\] for 16x16",
    ),
    "learning_rate": (tiny(learning_rate=-1), "learning_rate must be a finite number > 0 or a schedule"),
    "features_dim": (
        encoder(features_dim=0),
        "RAPSAC features_extractor_kwargs: features_dim must be an integer >= 1",
    ),
    "n_critics": (
        tiny(policy_kwargs=dict(n_critics=0)),
        "RAPSAC policy_kwargs: n_critics must be an integer >= 1",
    ),
    "batch_size=-4": (tiny(batch_size=-4), "batch_size must be an integer >= 1, got -4"),
    "misspelt keyword": (
        tiny(rap_cof=1),
        r"RAPSAC\(\) got an unexpected keyword argument 'rap_cof'. Did you mean 'rap_coef'",
    ),
    "misspelt keyword, PixelSAC": (
        tiny(PixelSAC, tua=0.1),
        r"PixelSAC\(\) got an unexpected keyword argument 'tua'",
    ),
    "MultiInputPolicy": (
        tiny(policy="MultiInputPolicy"),
        "'MultiInputPolicy' is not supported, nor are Dict .*FlattenObservation",
    ),
    "unknown policy": (
        tiny(policy="CNNPolicy"),
        "policy must be one of 'CnnPolicy', 'MlpPolicy' .*got 'CNNPolicy'",
    ),
    "Dict observations": (tiny(env=DictObservations()), "RAPSAC does not support Dict observation spaces"),
    "preset": (tiny(preset="nope"), "preset must be one of 'default', 'paper', 'official', got 'nope'"),
    "ent_coef": (tiny(ent_coef="auto_-1"), "ent_coef must be a finite number >= 0, 'auto' or 'auto_<initial"),
    "gradient_steps": (tiny(gradient_steps=0), r"gradient_steps must be an integer >= 1, or -1"),
    "train_freq": (tiny(train_freq=(1, "epoch")), "train_freq must be an integer >= 1 or a tuple"),
    "target_update_interval": (
        tiny(target_update_interval=0),
        "target_update_interval must be an integer >= 1",
    ),
    "seed": (tiny(seed=-1), r"seed must be None or an integer in \[0, 4294967295\], got -1"),
    "device": (tiny(device="gpu9"), "device must be 'auto', a torch device name"),
    "verbose": (tiny(verbose=5), r"verbose must be an integer in \[0, 2\], got 5"),
    "critic_loss": (tiny(PixelSAC, critic_loss="l1"), "PixelSAC: critic_loss must be one of 'mse', 'huber'"),
    "sigma bounds": (tiny(reward_sigma_bounds=(1.0, 0.5)), "reward_sigma_bounds must be None or a pair"),
    "n_augmentations": (tiny(DrQSAC, n_augmentations=0), "n_augmentations must be an integer >= 1, got 0"),
    "net_arch": (tiny(policy_kwargs=dict(net_arch=[0])), "net_arch must be None or a list"),
    "log_std_bounds": (tiny(policy_kwargs=dict(log_std_bounds=(2, -10))), "log_std_bounds must be a pair"),
    "kernels": (encoder(kernels=[], strides=[]), "kernels must be a non-empty list or tuple"),
    # envs
    "id names the background": (
        lambda: gym.make(DMC, background="noise"),
        "background='noise' contradicts the env id, which fixes background='natural'",
    ),
    "id names the pendulum's background": (
        lambda: gym.make("PixelPendulum-none-v0", background="noise"),
        "contradicts the env id",
    ),
    "action_repeat=-2": (
        lambda: gym.make(DMC, action_repeat=-2),
        "DMCEnv: action_repeat must be None or an integer >= 1, got -2",
    ),
    "action_repeat=0": (
        lambda: gym.make(DMC, action_repeat=0),
        "action_repeat must be None or an integer >= 1, got 0",
    ),
    "image_size": (lambda: gym.make(DMC, image_size=0), "DMCEnv: image_size must be an integer >= 1, got 0"),
    "frame_stack": (lambda: gym.make(DMC, frame_stack=0), "frame_stack must be an integer >= 1, got 0"),
    "split": (lambda: gym.make(DMC, split="test"), "split must be one of 'train', 'eval', got 'test'"),
    "max_videos": (lambda: gym.make(DMC, max_videos=0), "max_videos must be None or an integer >= 1"),
    "video_dir is a file": (
        lambda: gym.make("PixelPendulum-natural-v0", video_dir=__file__),
        "is a file, not a folder",
    ),
    "pendulum image_size": (
        lambda: gym.make("PixelPendulum-none-v0", image_size=4),
        "image_size must be an integer >= 8",
    ),
    "robosuite horizon": (
        lambda: RobosuiteEnv(horizon=0),
        "RobosuiteEnv: horizon must be an integer >= 1, got 0",
    ),
    "highway lanes": (
        lambda: HighwayPixelsEnv(lanes=0),
        "HighwayPixelsEnv: lanes must be an integer >= 1, got 0",
    ),
    "carla port": (lambda: CarlaEnv(port=0), r"CarlaEnv: port must be an integer in \[1, 65535\], got 0"),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_bad_input_is_refused_naming_the_argument_and_what_is_allowed(case, monkeypatch):
    make, match = REFUSED[case]
    built = []
    monkeypatch.setattr(
        "stable_baselines3.common.off_policy_algorithm.OffPolicyAlgorithm._setup_model",
        lambda self: built.append(self),
    )
    error = TypeError if "misspelt" in case else ValueError
    with pytest.raises(error, match=match):
        make()
    assert not built  # refused before the buffer and the networks


def test_an_env_id_is_not_made_when_an_argument_is_bad(monkeypatch):
    monkeypatch.setattr("sb3_rap.algos.metric_sac.maybe_make_env", lambda *a: pytest.fail("env made"))
    with pytest.raises(ValueError, match="batch_size"):
        RAPSAC("CnnPolicy", DMC, batch_size=0)


def test_float_images_are_taken_as_they_are_with_normalize_images_false(tmp_path):
    with pytest.raises(
        ValueError, match=r"not uint8 in \[0, 255\].*normalize_images=False"
    ):  # by the encoder
        tiny(env=FloatImages())()
    model = tiny(env=FloatImages(), policy_kwargs=dict(normalize_images=False))()
    model.learn(30)
    assert math.isfinite(model.logger.name_to_value["train/rap_loss"])
    model.save(tmp_path / "model")
    obs = FloatImages().reset()[0]
    loaded = RAPSAC.load(tmp_path / "model", env=FloatImages(), device="cpu")
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


def test_the_rules_name_the_envs_own_choices():
    assert validation.BACKGROUND.options == BACKGROUNDS and validation.SPLIT.options == SPLITS


CONFIG_REFUSED = {
    "preset: nope": "preset must be one of 'default', 'paper', 'official', got 'nope'",
    "batch_size: 0": "batch_size must be an integer >= 1, got 0",
    "rap_coef: -1.0": "rap_coef must be None or a finite number >= 0, got -1.0",
    "n_timesteps: 0": "n_timesteps must be an integer >= 1, got 0",
    "env_kwargs: {action_repeat: 0}": "env_kwargs: action_repeat must be None or an integer >= 1, got 0",
    "policy_kwargs: {features_extractor_kwargs: {features_dim: 0}}": "features_dim must be an integer >= 1",
}


@pytest.mark.parametrize("line", list(CONFIG_REFUSED))
def test_check_config_checks_the_values(line, tmp_path, capsys):
    conf = tmp_path / "rapsac.yml"
    conf.write_text(f"{DMC}:\n  n_timesteps: 100\n  {line}\n")
    with pytest.raises(SystemExit, match=f"rapsac.yml: {DMC}.*{CONFIG_REFUSED[line]}"):
        cli(["check-config", str(conf)])


@pytest.mark.parametrize(
    "option, match",
    [
        (["--set", "preset=nope"], "preset must be one of"),
        (["--eval-episodes", "0"], "eval_episodes must be an integer >= 1, got 0"),
        (["--eval-freq", "0"], "eval_freq must be an integer >= 1, got 0"),
        (["--workers", "0"], "--workers must be an integer >= 1, got 0"),
        (["--threads", "0"], "threads must be None or an integer >= 1"),
    ],
)
def test_run_checks_every_run_and_option_before_writing_anything(option, match, tmp_path):
    out = tmp_path / "results"
    with pytest.raises(SystemExit, match=match):
        cli(
            [
                "run",
                "--methods",
                "rapsac,pixelsac",
                "--tasks",
                DMC,
                "--timesteps",
                "10",
                "--out",
                str(out),
                *option,
            ]
        )
    assert not out.exists()


def test_demo_and_zoo_end_with_a_message(tmp_path, capsys):
    with pytest.raises(SystemExit, match="sb3-rap demo: error: Environment `nope` doesn't exist"):
        cli(["demo", "--env", "nope", "--out", str(tmp_path / "demo")])
    with pytest.raises(SystemExit, match="--eval-episodes must be an integer >= 1, got 0"):
        cli(["demo", "--eval-episodes", "0", "--out", str(tmp_path / "demo")])
    assert not (tmp_path / "demo").exists()
    with pytest.raises(SystemExit, match="error: unknown command 'foo'; choose train or enjoy"):
        zoo(["foo"])
    zoo(["--help"])  # returns: exit status 0
    assert "python -m sb3_rap.zoo train|enjoy" in capsys.readouterr().out
    with pytest.raises(
        SystemExit, match=r"zoo train: error: --hyperparams .*batch_size must be an integer >= 1"
    ):
        zoo(["train", "--algo", "rapsac", "--env", DMC, "--hyperparams", "batch_size:0"])
    with pytest.raises(SystemExit, match="net_arch must be"):
        zoo(["train", "--algo", "rapsac", "--env", DMC, "--hyperparams", "policy_kwargs:dict(net_arch=[0])"])
