"""RAP's peers share one MetricSAC: structure, options, save/load, logs and input checks."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.wrappers import TransformReward

from peers_helpers import (
    ALGOS,
    PEERS,
    make_pendulum,
    make_pixel_cartpole,
    tiny_kwargs,
)
from sb3_rap import DBCSAC, RAPSAC, DrQSAC, MetricSAC, MICoSAC, PixelSAC
from sb3_rap.objectives.dbc import DBCObjective
from sb3_rap.objectives.mico import MICoObjective

# The only methods a peer may define: its objective factory, its augmentation, its constructor.
ALLOWED_METHODS = {"__init__", "_make_objective", "_augment"}

# Each peer's constructor options beyond MetricSAC's, with a non-default value for each.
OPTIONS = {
    MICoSAC: dict(mico_weight=0.3, beta=0.2),
    DBCSAC: dict(
        bisim_coef=0.4,
        dynamics_coef=0.1,
        reward_coef=0.2,
        dynamics_sigma_bounds=(1e-3, 5.0),
        head_hidden=24,
        per_dimension=False,
    ),
    DrQSAC: dict(image_pad=2, n_augmentations=3),
    PixelSAC: dict(),
}

# The losses each algorithm logs beyond SAC's own.
OWN_LOSSES = {
    RAPSAC: {"rap_loss", "reward_loss", "dynamics_loss"},
    MICoSAC: {"mico_loss"},
    DBCSAC: {"bisim_loss", "dynamics_loss", "reward_loss"},
    DrQSAC: set(),
    PixelSAC: set(),
}
SAC_LOSSES = {"critic_loss", "actor_loss", "ent_coef_loss", "ent_coef"}


def _signature_options(cls: type) -> set[str]:
    skip = {"self", "policy", "env", "_init_setup_model", "kwargs"}
    return set(inspect.signature(cls.__init__).parameters) - skip


@pytest.mark.parametrize("algo", PEERS)
def test_peer_defines_only_its_objective_or_augmentation(algo):
    assert algo.__bases__ == (MetricSAC,)
    descriptors = (property, staticmethod, classmethod)
    methods = {name for name, v in vars(algo).items() if callable(v) or isinstance(v, descriptors)}
    assert methods <= ALLOWED_METHODS, methods - ALLOWED_METHODS
    assert algo.train is MetricSAC.train and algo._gradient_step is MetricSAC._gradient_step


@pytest.mark.parametrize("algo", PEERS)
def test_peer_options_are_its_objectives_only(algo):
    extra = _signature_options(algo) - _signature_options(MetricSAC)
    assert extra == set(OPTIONS[algo])
    if algo is PixelSAC:  # its __init__ only checks the keywords it passes on (to name PixelSAC in errors)
        assert list(inspect.signature(algo.__init__).parameters) == ["self", "policy", "env", "kwargs"]


def test_options_reach_the_objective_and_the_augmentation():
    env = make_pixel_cartpole()
    mico = MICoSAC("CnnPolicy", env, **OPTIONS[MICoSAC], **tiny_kwargs(MICoSAC))
    assert isinstance(mico.objective, MICoObjective)
    assert (mico.objective.mico_weight, mico.objective.beta) == (0.3, 0.2)
    dbc = DBCSAC("CnnPolicy", env, **{**tiny_kwargs(DBCSAC), **OPTIONS[DBCSAC]})
    assert isinstance(dbc.objective, DBCObjective)
    objective = dbc.objective
    assert (objective.bisim_coef, objective.dynamics_coef, objective.reward_coef) == (0.4, 0.1, 0.2)
    assert (dbc.objective.dynamics_head.sigma_min, dbc.objective.dynamics_head.sigma_max) == (1e-3, 5.0)
    assert dbc.objective.reward_decoder[0].out_features == 24
    drq = DrQSAC("CnnPolicy", env, **OPTIONS[DrQSAC], **tiny_kwargs(DrQSAC))
    assert drq.objective is None and (drq.image_pad, drq.n_augmentations) == (2, 3)
    assert PixelSAC("CnnPolicy", env, **tiny_kwargs(PixelSAC)).objective is None
    assert MetricSAC.n_augmentations == 1  # DrQ's setting stays on its instances


def test_micosac_differs_from_pixelsac_by_its_loss_only():
    def encoder_after(algo, **options):
        model = algo("CnnPolicy", make_pixel_cartpole(), **options, **tiny_kwargs(algo))
        model.learn(70)
        return [p.detach().clone() for p in model.policy.encoder.parameters()]

    pixel = encoder_after(PixelSAC)
    assert all(torch.equal(a, b) for a, b in zip(pixel, encoder_after(MICoSAC, mico_weight=0.0)))
    assert not all(torch.equal(a, b) for a, b in zip(pixel, encoder_after(MICoSAC, mico_weight=0.5)))


@pytest.mark.parametrize("bad", [dict(n_augmentations=0), dict(image_pad=-1)])
def test_drqsac_rejects_bad_options(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        DrQSAC("MlpPolicy", make_pendulum(), **bad, **tiny_kwargs(DrQSAC, pixels=False))


@pytest.mark.parametrize("algo", ALGOS)
def test_logs_its_own_losses(algo):
    model = algo("CnnPolicy", make_pixel_cartpole(), **tiny_kwargs(algo))
    model.learn(55)
    model.train(gradient_steps=2, batch_size=16)
    logged = {key.removeprefix("train/") for key in model.logger.name_to_value if key.startswith("train/")}
    assert OWN_LOSSES[algo] | SAC_LOSSES <= logged
    others = set().union(*OWN_LOSSES.values()) - OWN_LOSSES[algo]
    assert not others & logged
    for key in OWN_LOSSES[algo] | SAC_LOSSES:
        assert np.isfinite(model.logger.name_to_value[f"train/{key}"]), key


@pytest.mark.parametrize("algo", ALGOS)
def test_logs_the_mean_q_and_td_target(algo):
    model = algo("MlpPolicy", make_pendulum(), **tiny_kwargs(algo, pixels=False, learning_starts=20))
    model.learn(30)
    for key in ("train/q_mean", "train/target_q_mean"):
        assert np.isfinite(model.logger.name_to_value[key]), key


def _options(algo: type) -> dict:
    return dict(OPTIONS.get(algo, dict(rap_coef=0.3)))


@pytest.mark.parametrize("algo", ALGOS)
def test_save_load_round_trip_and_continue(algo, tmp_path):
    env = make_pixel_cartpole()
    model = algo("CnnPolicy", env, **{**tiny_kwargs(algo), **_options(algo)})
    model.learn(60)
    obs = np.stack([env.observation_space.sample() for _ in range(4)])
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model.zip")

    loaded = algo.load(tmp_path / "model.zip", env=make_pixel_cartpole(), device="cpu")
    actions, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, expected)
    for name, value in _options(algo).items():  # SB3 stores tuples as JSON lists
        assert getattr(loaded, name) == (list(value) if isinstance(value, tuple) else value), name
    assert type(loaded.objective) is type(model.objective)
    if model.objective is not None:
        saved, restored = model.objective.state_dict(), loaded.objective.state_dict()
        assert saved.keys() == restored.keys()
        for key in saved:
            assert torch.equal(saved[key], restored[key]), key
    for a, b in zip(model.policy.encoder_target.parameters(), loaded.policy.encoder_target.parameters()):
        assert torch.equal(a, b)

    n_updates = loaded._n_updates
    loaded.learn(20, reset_num_timesteps=False)
    assert loaded._n_updates == n_updates + 20 and loaded.num_timesteps == 80


class DiscreteActions(gym.Wrapper):
    def __init__(self, env):
        super().__init__(env)
        self.action_space = gym.spaces.Discrete(3)


@pytest.mark.parametrize("algo", ALGOS)
def test_rejects_discrete_actions(algo):
    with pytest.raises(ValueError, match="continuous action space"):
        algo("CnnPolicy", DiscreteActions(make_pixel_cartpole()), **tiny_kwargs(algo))
    with pytest.raises(ValueError, match="continuous action space"):
        algo("MlpPolicy", "CartPole-v1", **tiny_kwargs(algo, pixels=False))


@pytest.mark.parametrize("algo", ALGOS)
def test_rejects_vector_observations_with_cnn_policy(algo):
    with pytest.raises(ValueError, match="image observation space"):
        algo("CnnPolicy", make_pendulum(), **tiny_kwargs(algo))


@pytest.mark.parametrize("algo", ALGOS)
def test_rejects_too_small_images(algo):
    with pytest.raises(ValueError, match="too small"):
        algo("CnnPolicy", make_pixel_cartpole(size=8), **tiny_kwargs(algo))


@pytest.mark.parametrize("algo", ALGOS)
def test_rejects_nan_rewards(algo):
    env = TransformReward(make_pendulum(), lambda r: float("nan"))
    model = algo("MlpPolicy", env, **tiny_kwargs(algo, pixels=False))
    with pytest.raises(ValueError, match="non-finite reward"):
        model.learn(60)
