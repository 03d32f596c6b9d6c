"""RAPSAC structure, SB3 behaviour (save/load, logging, callbacks) and bad input."""

import math
from collections import defaultdict

import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from conftest import TINY_CNN_KWARGS, TinyImageEnv
from sb3_rap import RAPSAC
from sb3_rap.algos.policies import BoundedActor
from sb3_rap.objectives.rap import RAPObjective


def tiny_rapsac(env=None, **kwargs):
    params = dict(
        buffer_size=500,
        learning_starts=32,
        batch_size=16,
        policy_kwargs=TINY_CNN_KWARGS,
        seed=0,
        device="cpu",
    )
    params.update(kwargs)
    return RAPSAC("CnnPolicy", env or TinyImageEnv(), **params)


def params_of(module):
    return [p.detach().clone() for p in module.parameters()]


def changed(before, module):
    return any(not torch.equal(a, b) for a, b in zip(before, module.parameters()))


def test_defaults_are_table_2_dmc_column():
    model = RAPSAC("CnnPolicy", TinyImageEnv(size=84), buffer_size=10, device="cpu")
    assert (model.batch_size, model.gamma, model.learning_rate) == (128, 0.99, 5e-4)
    assert model.ent_coef_optimizer.param_groups[0]["lr"] == 1e-4
    assert model.target_entropy == -1.0
    assert (model.tau, model.encoder_tau) == (0.01, 0.05)
    assert (model.target_update_interval, model.actor_update_interval) == (2, 2)
    assert (model.rap_coef, model.dynamics_coef, model.angle_weight) == (0.1, 1e-4, 10.0)
    # the default's RAP update (docs/learning.md 1i, 1k); Table 2's alpha_RAP and Algorithm 1's separate
    # step are the presets'
    assert (model.aux_update, model.objective.form) == ("joint", "scaled_square")
    # Def. 5.4's parts in fitted units (docs/learning.md 1l); the presets measure them in its fixed ones
    assert model.metric_units == "fitted" and model.objective.units is not None
    for preset in ("paper", "official"):
        literal = RAPSAC("CnnPolicy", TinyImageEnv(size=84), buffer_size=10, device="cpu", preset=preset)
        assert (literal.rap_coef, literal.aux_update, literal.objective.form) == (0.5, "separate", "square")
        assert literal.objective.units is None
    assert model.actor.log_std_bounds == (-10.0, 2.0)
    encoder = model.policy.encoder
    convs = [m for m in encoder.convs if isinstance(m, torch.nn.Conv2d)]
    assert [c.kernel_size[0] for c in convs] == [3, 3, 3, 3]
    assert [c.stride[0] for c in convs] == [2, 1, 1, 1]
    assert all(c.out_channels == 32 for c in convs)
    assert encoder.features_dim == 100 and isinstance(encoder.head[1], torch.nn.LayerNorm)
    # App. B.3: 3 fully connected layers of width 1024 for actor and Q-networks
    q_linears = [m for m in model.critic.q_networks[0] if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in q_linears] == [1024, 1024, 1]
    assert isinstance(model.objective, RAPObjective)
    assert model.objective.reward_head.net[0].out_features == 512


def test_driving_encoder_variant():
    from sb3_rap.nn.encoders import DRIVING_CONV

    env = TinyImageEnv(size=84)
    model = tiny_rapsac(env, policy_kwargs=dict(net_arch=[8], features_extractor_kwargs=DRIVING_CONV))
    convs = [m for m in model.policy.encoder.convs if isinstance(m, torch.nn.Conv2d)]
    assert [c.kernel_size[0] for c in convs] == [5, 3, 3, 3] and [c.stride[0] for c in convs] == [2, 2, 2, 2]
    assert convs[0].out_channels == 64


def test_pixel_observations_use_the_frame_once_buffer():
    from sb3_rap.buffers import FrameStackReplayBuffer

    assert isinstance(tiny_rapsac().replay_buffer, FrameStackReplayBuffer)
    assert type(tiny_rapsac(env=TinyImageEnv(channels=3)).replay_buffer).__name__ == "ReplayBuffer"


@pytest.mark.parametrize("actor_encoder", ["tied", "shared"])
def test_one_encoder_trunk_shared_by_actor_and_critic(actor_encoder):
    model = tiny_rapsac(policy_kwargs={**TINY_CNN_KWARGS, "actor_encoder": actor_encoder})
    policy = model.policy
    assert policy.critic.features_extractor is policy.encoder
    assert policy.critic_target.features_extractor is policy.encoder_target
    if actor_encoder == "shared":
        assert policy.actor.features_extractor is policy.encoder
    else:  # the released code's: the critic's conv layers (the same tensors), a Linear -> LayerNorm of its own
        own = policy.actor.features_extractor
        assert own._critic_encoder[0] is policy.encoder
        assert isinstance(own.head[1], torch.nn.LayerNorm)
        assert not {id(p) for p in own.parameters()} & {id(p) for p in policy.encoder.parameters()}
    assert policy.encoder_target is not policy.encoder
    encoder_ids = {id(p) for p in policy.encoder.parameters()}
    actor_opt = {id(p) for g in model.actor.optimizer.param_groups for p in g["params"]}
    critic_opt = {id(p) for g in model.critic.optimizer.param_groups for p in g["params"]}
    assert not encoder_ids & actor_opt, "the actor must not train the encoder"
    assert encoder_ids <= critic_opt, "the critic trains the encoder"
    assert {id(p) for p in model.actor.parameters()} - encoder_ids == actor_opt, "the actor trains its own"
    assert not actor_opt & critic_opt
    assert isinstance(model.actor, BoundedActor)


@pytest.mark.parametrize("actor_encoder", ["tied", "shared"])
def test_actor_step_leaves_encoder_unchanged(actor_encoder):
    model = tiny_rapsac(policy_kwargs={**TINY_CNN_KWARGS, "actor_encoder": actor_encoder})
    model.learn(40)
    obs = model.replay_buffer.sample(16).observations
    trunk, z = (t.detach() for t in model.policy.trunk_and_embed(obs))
    actor_own = [p for p in model.actor.optimizer.param_groups[0]["params"]]
    encoder_before, critic_before = params_of(model.policy.encoder), params_of(model.critic)
    actor_before = [p.detach().clone() for p in actor_own]
    logs = defaultdict(list)
    model._actor_and_alpha_step(trunk, z, torch.tensor(0.1), logs)
    assert not changed(encoder_before, model.policy.encoder)
    assert not changed(critic_before, model.critic)
    moved = [not torch.equal(a, p) for a, p in zip(actor_before, actor_own)]
    assert all(moved), "every weight the actor owns moves (its own head's included)"


def test_tied_actor_head_reads_the_critics_trunk_and_acts_with_it():
    """The actor's features are its own head over the critic's trunk, on the acting path (predict) and
    the training path (one encoder pass) alike; the critic's loss does not reach the actor's head."""
    model = tiny_rapsac()
    model.learn(40)
    policy, obs = model.policy, model.replay_buffer.sample(8).observations
    own = policy.actor.features_extractor
    trunk, z = policy.trunk_and_embed(obs)
    from_pass = policy.actor_features(trunk, z)
    torch.testing.assert_close(from_pass, own.head(policy.encoder.trunk(obs.float() / 255.0)))
    torch.testing.assert_close(policy.actor.extract_features(obs, own), from_pass)
    actions = model.replay_buffer.sample(8).actions
    model.actor.optimizer.zero_grad(set_to_none=True)
    model.critic.optimizer.zero_grad(set_to_none=True)
    sum(q.sum() for q in policy.q_values(policy.critic, z, actions)).backward()
    assert all(p.grad is None for p in own.parameters())
    assert all(p.grad is not None for p in policy.encoder.parameters())


def test_target_encoder_moves_by_tau_phi():
    model = tiny_rapsac(encoder_tau=0.25, tau=0.5)
    model.learn(40)
    policy = model.policy
    target_before = params_of(policy.encoder_target)
    q_target_before = [p.detach().clone() for p in model._q_head_parameters(policy.critic_target)]
    model._n_updates = 2  # a step on which targets update (not the first: no initial updates)
    model.train(gradient_steps=1, batch_size=16)
    for old, online, new in zip(
        target_before, policy.encoder.parameters(), policy.encoder_target.parameters()
    ):
        torch.testing.assert_close(new, 0.75 * old + 0.25 * online)
    q_online, q_target = (
        model._q_head_parameters(policy.critic),
        model._q_head_parameters(policy.critic_target),
    )
    assert len(q_online) == len(q_target_before) > 0
    for old, online, new in zip(q_target_before, q_online, q_target):
        torch.testing.assert_close(new, 0.5 * old + 0.5 * online)
    # an odd step (interval 2) leaves the targets alone
    target_now = params_of(policy.encoder_target)
    model.train(gradient_steps=1, batch_size=16)
    assert not changed(target_now, policy.encoder_target)


def test_rap_loss_changes_encoder_and_heads():
    """The RAP objective alone, through its own optimiser, moves the encoder and the heads."""
    model = tiny_rapsac(aux_update="separate")
    model.learn(40)
    data = model.replay_buffer.sample(16)
    z = model.policy.extract_features(data.observations, model.policy.encoder)
    z_next = model.policy.extract_features(data.next_observations, model.policy.encoder_target).detach()
    z_target = model.policy.extract_features(data.observations, model.policy.encoder_target).detach()
    from sb3_rap.objectives.base import MetricBatch

    batch = MetricBatch(z, z_next, z_target, data.actions, data.rewards, data.dones, model.gamma)
    encoder_before = params_of(model.policy.encoder)
    heads_before = params_of(model.objective)
    loss, _ = model.objective(batch)
    model.objective_optimizer.zero_grad()
    loss.backward()
    model.objective_optimizer.step()
    assert changed(encoder_before, model.policy.encoder)
    assert changed(heads_before, model.objective)


@pytest.mark.parametrize("trains_norm_affine", [True, False])
def test_objective_reaches_the_layernorm_affine_only_when_asked(trains_norm_affine):
    """objective_trains_norm_affine=False: the objective sees the same z, and its gradient reaches the
    encoder's Linear but not the final LayerNorm's gain and bias; the critic's still does."""
    model = tiny_rapsac(objective_trains_norm_affine=trains_norm_affine)
    model.learn(40)
    data = model.replay_buffer.sample(16)
    trunk, z, critic_loss, aux_loss = model._losses(data, torch.tensor(0.1), defaultdict(list))
    linear, norm = model.policy.encoder.head
    torch.testing.assert_close(model.policy.encoder.head_fixed_norm_affine(trunk), z, rtol=0, atol=0)
    aux = torch.autograd.grad(
        aux_loss, [linear.weight, norm.weight, norm.bias], allow_unused=True, retain_graph=True
    )
    assert aux[0] is not None and aux[0].abs().sum() > 0
    assert all((g is not None and g.abs().sum() > 0) == trains_norm_affine for g in aux[1:])
    critic = torch.autograd.grad(critic_loss, [norm.weight, norm.bias])
    assert all(g.abs().sum() > 0 for g in critic)


@pytest.mark.parametrize("aux_update", ["joint", "separate"])
def test_objective_reaches_the_trunk_only_when_asked(aux_update):
    """objective_trains_trunk=False: the objective sees the same z, and its gradient reaches the
    encoder's head (Linear and LayerNorm) but not the trunk; the critic's still reaches the trunk, and
    Algorithm 1's separate step hands the objective's optimiser no gradient for the trunk."""
    model = tiny_rapsac(objective_trains_trunk=False, aux_update=aux_update)
    model.learn(40)
    data = model.replay_buffer.sample(16)
    trunk, z, critic_loss, aux_loss = model._losses(data, torch.tensor(0.1), defaultdict(list))
    torch.testing.assert_close(model.policy.encoder.head(trunk), z, rtol=0, atol=0)
    head = list(model.policy.encoder.head.parameters())
    trunk_params = [p for p in model.policy.encoder.parameters() if all(p is not h for h in head)]
    aux = torch.autograd.grad(aux_loss, head + trunk_params, allow_unused=True, retain_graph=True)
    assert all(g is not None and g.abs().sum() > 0 for g in aux[: len(head)])
    assert all(g is None for g in aux[len(head) :])
    critic = torch.autograd.grad(critic_loss, trunk_params, retain_graph=True)
    assert all(g.abs().sum() > 0 for g in critic)
    model._critic_and_objective_step(critic_loss, aux_loss)
    if aux_update == "separate":  # the objective's step reads these grads after the critic's step
        assert all(p.grad is None for p in trunk_params)


def test_critic_and_rap_losses_step_the_encoder_with_separate_adams():
    """Algorithm 1 steps 3 and 8: the encoder is in the critic's optimiser and in the objective's,
    each with its own Adam moments, and both moments are filled by one gradient step."""
    model = tiny_rapsac(aux_update="separate")
    model.learn(40)
    encoder = list(model.policy.encoder.parameters())
    in_objective = {id(p) for g in model.objective_optimizer.param_groups for p in g["params"]}
    assert {id(p) for p in encoder} <= in_objective
    assert {id(p) for p in model.objective.parameters()} <= in_objective
    critic_state, objective_state = model.critic.optimizer.state, model.objective_optimizer.state
    first = encoder[0]
    assert not torch.equal(critic_state[first]["exp_avg"], objective_state[first]["exp_avg"])
    assert int(critic_state[first]["step"]) == int(objective_state[first]["step"]) == model._n_updates


def test_train_logs_all_losses_to_sb3_logger(tmp_path):
    model = tiny_rapsac()
    model.set_logger(configure(str(tmp_path), ["csv", "tensorboard"]))
    model.learn(100, log_interval=1)
    import pandas as pd

    progress = pd.read_csv(tmp_path / "progress.csv")
    for key in (
        "train/rap_loss",
        "train/reward_loss",
        "train/dynamics_loss",
        "train/critic_loss",
        "train/actor_loss",
        "train/ent_coef",
        "train/ent_coef_loss",
    ):
        assert (
            key in progress and np.isfinite(progress[key].dropna()).all() and progress[key].notna().any()
        ), key
    assert list(tmp_path.glob("events.out.tfevents*")), "tensorboard events written"


def test_save_load_round_trip_is_exact(tmp_path):
    model = tiny_rapsac()
    model.learn(80)
    obs = model.replay_buffer.sample(5).observations.numpy().astype(np.uint8)
    action_before, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "rapsac.zip")
    loaded = RAPSAC.load(tmp_path / "rapsac.zip", env=TinyImageEnv(), device="cpu")

    action_after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(action_before, action_after)
    for name in ("encoder", "encoder_target", "critic_target"):
        a, b = getattr(model.policy, name).state_dict(), getattr(loaded.policy, name).state_dict()
        assert all(torch.equal(a[k], b[k]) for k in a), name
    a, b = model.objective.state_dict(), loaded.objective.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    opt_a, opt_b = model.objective_optimizer.state_dict(), loaded.objective_optimizer.state_dict()
    assert opt_a["state"].keys() == opt_b["state"].keys()
    assert all(
        torch.equal(opt_a["state"][k]["exp_avg"], opt_b["state"][k]["exp_avg"]) for k in opt_a["state"]
    )
    assert torch.equal(model.log_ent_coef, loaded.log_ent_coef)
    assert loaded.ent_coef_optimizer.param_groups[0]["lr"] == 1e-4
    assert (loaded.encoder_tau, loaded.actor_update_interval, loaded.angle_weight) == (0.05, 2, 10.0)

    loaded.learn(60, reset_num_timesteps=False)  # continues
    assert loaded.num_timesteps == 140


def test_save_load_keeps_preset_and_ablation_options(tmp_path):
    model = tiny_rapsac(
        preset="official", reward_correction=False, learned_dynamics=False, rap_form="signed_square"
    )
    model.save(tmp_path / "m.zip")
    loaded = RAPSAC.load(tmp_path / "m.zip", device="cpu")
    assert (loaded.angle_weight, loaded.next_state_distance, loaded.rap_huber) == (1e-6, "w2", True)
    assert (loaded.critic_loss, loaded.max_grad_norm, tuple(loaded.reward_sigma_bounds)) == (
        "huber",
        40.0,
        (1e-4, 1.0),
    )
    assert loaded.objective.reward_correction is False and loaded.objective.learned_dynamics is False
    assert loaded.objective.form == "signed_square" and tiny_rapsac().objective.form == "scaled_square"


@pytest.mark.parametrize(
    "preset, next_state_encoder, residual",
    [("default", "target", True), ("paper", "online", False), ("official", "online", False)],
)
def test_presets_choose_the_next_state_encoder(preset, next_state_encoder, residual):
    model = tiny_rapsac(preset=preset)
    assert (model.next_state_encoder, model.residual_dynamics) == (next_state_encoder, residual)
    assert model.objective.needs_target_embedding == (next_state_encoder == "target")
    assert model.objective.dynamics_head.residual is residual
    overridden = tiny_rapsac(preset=preset, next_state_encoder="online", residual_dynamics=not residual)
    assert overridden.objective.dynamics_head.residual is not residual


@pytest.mark.parametrize(
    "preset, heads_train_encoder", [("default", False), ("paper", False), ("official", True)]
)
def test_presets_choose_whether_the_heads_train_the_encoder(preset, heads_train_encoder):
    model = tiny_rapsac(preset=preset)
    assert model.heads_train_encoder is model.objective.heads_train_encoder is heads_train_encoder
    overridden = tiny_rapsac(preset=preset, heads_train_encoder=not heads_train_encoder)
    assert overridden.objective.heads_train_encoder is not heads_train_encoder


def test_official_preset_values_and_override():
    model = tiny_rapsac(preset="official", angle_weight=1e-3)
    assert model.angle_weight == 1e-3 and model.next_state_distance == "w2"
    assert model.objective.reward_head.sigma_max == 1.0 and model.reward_coef == 0.5
    with pytest.raises(ValueError, match="preset must be one of 'default', 'paper', 'official', got 'mine'"):
        tiny_rapsac(preset="mine")


def test_callbacks_progress_bar_and_evaluate_policy(tmp_path):
    model = tiny_rapsac()
    eval_cb = EvalCallback(
        TinyImageEnv(), eval_freq=30, n_eval_episodes=2, best_model_save_path=str(tmp_path)
    )
    ckpt_cb = CheckpointCallback(save_freq=50, save_path=str(tmp_path / "ckpt"))
    model.learn(60, callback=[eval_cb, ckpt_cb], progress_bar=True)
    assert (tmp_path / "best_model.zip").exists() and list((tmp_path / "ckpt").glob("*.zip"))
    mean, std = evaluate_policy(model, TinyImageEnv(), n_eval_episodes=2)
    assert math.isfinite(mean) and math.isfinite(std)


@pytest.mark.parametrize("rap_form", ["root", "scaled_square", "operator_square"])
@pytest.mark.parametrize("mixed_precision", [False, True])
def test_learning_step_is_finite_in_fp32_and_bf16(mixed_precision, rap_form):
    model = tiny_rapsac(mixed_precision=mixed_precision, rap_form=rap_form)
    model.learn(80)
    for key in ("train/rap_loss", "train/critic_loss", "train/actor_loss"):
        assert math.isfinite(model.logger.name_to_value[key])


# ---------------------------------------------------------------------------------- bad input
def test_discrete_action_space_is_rejected():
    with pytest.raises(ValueError, match="continuous action space"):
        RAPSAC("MlpPolicy", "CartPole-v1")


def test_cnn_policy_rejects_vector_observations():
    with pytest.raises(ValueError, match="image observation space.*MlpPolicy"):
        RAPSAC("CnnPolicy", "Pendulum-v1")


def test_mlp_policy_rejects_images():
    with pytest.raises(ValueError, match="CnnPolicy"):
        RAPSAC("MlpPolicy", TinyImageEnv())


def test_too_small_image_is_rejected():
    with pytest.raises(ValueError, match="too small for the encoder"):
        RAPSAC(
            "CnnPolicy",
            TinyImageEnv(size=8),
            policy_kwargs=dict(features_extractor_kwargs=dict(strides=(2, 2, 2, 2))),
        )


def test_nan_reward_in_batch_is_rejected():
    env = TinyImageEnv(reward_fn=lambda t: float("nan") if t == 3 else 0.0)
    model = tiny_rapsac(env, learning_starts=10, batch_size=64)
    with pytest.raises(ValueError, match="non-finite reward"):
        model.learn(200)


def test_mlp_policy_runs_on_vector_observations():
    model = RAPSAC(
        "MlpPolicy", "Pendulum-v1", learning_starts=20, batch_size=16, policy_kwargs=dict(net_arch=[16])
    )
    model.learn(60)
    assert math.isfinite(model.logger.name_to_value["train/rap_loss"])


def test_joint_aux_update_steps_the_encoder_through_the_critic_optimiser():
    model = tiny_rapsac(aux_update="joint")
    in_objective = {id(p) for g in model.objective_optimizer.param_groups for p in g["params"]}
    assert in_objective == {id(p) for p in model.objective.parameters()}
    model.learn(60)
    assert math.isfinite(model.logger.name_to_value["train/rap_loss"])
    # the encoder has one Adam state, the critic's
    first = next(model.policy.encoder.parameters())
    assert first in model.critic.optimizer.state and first not in model.objective_optimizer.state
    with pytest.raises(ValueError, match="aux_update"):
        tiny_rapsac(aux_update="both")


def _losses_of_one_step(model, seed=0):
    np.random.seed(seed)
    torch.manual_seed(seed)
    model.train(gradient_steps=1, batch_size=32)
    return {
        k: model.logger.name_to_value[f"train/{k}"]
        for k in ("critic_loss", "rap_loss", "reward_loss", "actor_loss", "embedding_distance")
    }


# bf16 keeps 8 bits of each embedding coordinate, so an angle of ~0.02 rad between two nearby
# embeddings (this tiny model's, in the fitted angle unit of ~100) moves by ~10% between CPUs'
# bf16 kernels (measured 4% in the distance and 11% in the RAP loss on an AVX512-BF16 EPYC); the
# other losses sit on well-conditioned sums.
BF16_REL = {"rap_loss": 0.3, "embedding_distance": 0.3}


@pytest.mark.parametrize(
    "device",
    [
        "cpu",
        pytest.param(
            "cuda", marks=pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")
        ),
    ],
)
def test_bf16_losses_are_finite_and_close_to_fp32_on_the_same_batch(tmp_path, device):
    model = tiny_rapsac(
        env=TinyImageEnv(size=32), policy_kwargs=dict(net_arch=[64, 64]), batch_size=32, device=device
    )
    model.learn(100)
    model.save(tmp_path / "m.zip")
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    runs = {}
    for mixed_precision in (False, True):
        m = RAPSAC.load(tmp_path / "m.zip", device=device, mixed_precision=mixed_precision)
        m.load_replay_buffer(tmp_path / "buffer.pkl")
        m.set_logger(configure(None, []))
        m._n_updates = 2  # an actor step (not the first: no initial updates)
        assert m.bf16_autocast is mixed_precision
        runs[mixed_precision] = _losses_of_one_step(m)
    for key, fp32 in runs[False].items():
        bf16 = runs[True][key]
        assert math.isfinite(bf16), key
        assert bf16 == pytest.approx(fp32, rel=BF16_REL.get(key, 0.1), abs=1e-3), (key, fp32, bf16)


class FlatEncoder(BaseFeaturesExtractor):
    """An encoder without a trunk and a head of its own."""

    def __init__(self, observation_space, features_dim: int = 8):
        super().__init__(observation_space, features_dim)
        self.net = torch.nn.Sequential(
            torch.nn.Flatten(), torch.nn.Linear(int(np.prod(observation_space.shape)), features_dim)
        )

    def forward(self, observations):
        return self.net(observations.float())


def test_tied_actor_needs_a_trunk_encoder_and_shared_takes_any():
    kwargs = dict(features_extractor_class=FlatEncoder, net_arch=[16])
    with pytest.raises(ValueError, match="actor_encoder='tied' needs a TrunkEncoder.*FlatEncoder"):
        tiny_rapsac(policy_kwargs=kwargs)
    model = tiny_rapsac(policy_kwargs={**kwargs, "actor_encoder": "shared"})
    model.learn(40)
    assert model.policy.actor.features_extractor is model.policy.encoder
    for flag in ("objective_trains_norm_affine", "objective_trains_trunk"):
        with pytest.raises(ValueError, match=f"{flag}=False needs .*FlatEncoder"):
            tiny_rapsac(policy_kwargs={**kwargs, "actor_encoder": "shared"}, **{flag: False})


@pytest.mark.parametrize(("initial_updates", "expected"), [(-1, 32), (0, 1), (5, 5), (100, 100)])
def test_first_training_call_makes_the_initial_updates_at_once(initial_updates, expected):
    """When learning_starts (32) is reached, -1 (the released code's start) makes as many updates at once;
    0 (default) leaves SB3's one per step; then one per step in every case."""
    assert tiny_rapsac().initial_updates == 0
    model = tiny_rapsac(initial_updates=initial_updates)
    model.learn(33)  # the first training call, at step 33
    assert model._n_updates == expected
    model.learn(3, reset_num_timesteps=False)
    assert model._n_updates == expected + 3


def test_a_model_saved_before_actor_encoder_existed_loads_with_its_shared_actor(tmp_path):
    """Its policy_kwargs lack actor_encoder and its actor holds the critic's encoder: it is rebuilt with
    actor_encoder="shared" and acts as it did."""
    model = tiny_rapsac(policy_kwargs={**TINY_CNN_KWARGS, "actor_encoder": "shared"})
    model.learn(40)
    model.save(tmp_path / "old.zip")
    loaded = RAPSAC.load(
        tmp_path / "old.zip", custom_objects={"policy_kwargs": TINY_CNN_KWARGS}, device="cpu"
    )
    assert loaded.policy.actor_encoder == "shared"
    obs = model.replay_buffer.sample(4).observations.numpy()
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


def test_a_model_saved_before_fitted_units_existed_loads_in_the_fixed_units_it_learned_in(tmp_path):
    """Its saved objective has no ``units``: it is rebuilt with metric_units="fixed" and measures the
    same distances as before."""
    model = tiny_rapsac(metric_units="fixed")
    model.learn(40)
    model.save(tmp_path / "old.zip")
    # an old save has no metric_units: the class default, "fitted", is what it would get
    loaded = RAPSAC.load(tmp_path / "old.zip", custom_objects={"metric_units": "fitted"}, device="cpu")
    assert loaded.metric_units == "fixed" and loaded.objective.units is None
    z = torch.randn(3, loaded.features_dim)
    torch.testing.assert_close(
        loaded.objective.distance(z, z.roll(1, 0)), model.objective.distance(z, z.roll(1, 0))
    )
    fitted = tiny_rapsac()
    fitted.learn(40)
    fitted.save(tmp_path / "new.zip")
    again = RAPSAC.load(tmp_path / "new.zip", device="cpu")
    assert again.metric_units == "fitted"
    torch.testing.assert_close(again.objective.units.units(), fitted.objective.units.units())


def test_metric_projection_starts_as_a_rotation_and_is_trained_by_the_rap_loss():
    """``metric_projection``: Def. 5.4 of ``W z`` equals Def. 5.4 of z while W is orthogonal (norms and
    angles kept), the origin (absorbing state) stays put, and the RAP loss trains W and, through it, z."""
    from sb3_rap.nn.init import initialise
    from sb3_rap.objectives.base import MetricBatch

    torch.manual_seed(0)
    plain = RAPObjective(6, 2, hidden=8, metric_units="fixed")
    projected = RAPObjective(6, 2, hidden=8, metric_units="fixed", metric_projection=True)
    initialise(projected, "orthogonal")
    w = projected.projection.weight.detach()
    assert torch.allclose(w @ w.T, torch.eye(6), atol=1e-5)
    x, y = torch.randn(5, 6), torch.randn(5, 6)
    assert torch.allclose(projected.distance(x, y), plain.distance(x, y), atol=1e-4)
    assert torch.equal(projected._metric_space(torch.zeros(1, 6)), torch.zeros(1, 6))

    z = torch.randn(16, 6, requires_grad=True)
    batch = MetricBatch(
        z,
        torch.randn(16, 6),
        torch.randn(16, 6),
        torch.rand(16, 2),
        torch.randn(16, 1),
        torch.zeros(16, 1),
        0.99,
    )
    loss, _ = projected(batch)
    loss.backward()
    assert projected.projection.weight.grad.abs().sum() > 0
    assert z.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="next_state_distance='rap'"):
        RAPObjective(6, 2, metric_projection=True, next_state_distance="w2")


def test_rapsac_metric_projection_learns_saves_and_loads(tmp_path):
    model = tiny_rapsac(metric_projection=True)
    before = model.objective.projection.weight.detach().clone()
    model.learn(40)
    assert not torch.equal(before, model.objective.projection.weight)
    model.save(tmp_path / "m.zip")
    loaded = RAPSAC.load(tmp_path / "m.zip", device="cpu")
    assert loaded.metric_projection is True
    assert torch.equal(loaded.objective.projection.weight, model.objective.projection.weight)
    assert tiny_rapsac().objective.projection is None  # off by default
