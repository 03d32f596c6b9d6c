"""``critic_input``: the Q-networks read z over one running rms of the training batches
(``"running_rms"``, the default since docs/learning.md section 1aw), z itself (``"embedding"``, the presets
"paper" and "official"), z / rms(z) (``"rms"``, section 1ae) or each coordinate of z over its own running rms
(``"coordinate_rms"``, section 1az)."""

import math

import pytest
import torch

from conftest import TinyImageEnv
from peers_helpers import ALGOS, tiny_kwargs
from sb3_rap import RAPSAC, PixelSAC


def tiny(algo=RAPSAC, critic_input="rms"):
    kwargs = tiny_kwargs(algo)
    kwargs["policy_kwargs"] = {**kwargs["policy_kwargs"], "critic_input": critic_input}
    return algo("CnnPolicy", TinyImageEnv(), **kwargs)


def test_q_networks_read_the_embedding_divided_by_its_rms():
    model = tiny()
    policy = model.policy
    n = policy.critic.q_networks[0][0].in_features - 1  # features_dim, one action
    z = torch.zeros(2, n)
    z[0, :2] = torch.tensor([3.0, 4.0])  # rms = sqrt(25 / n)
    z[1] = 2.0  # rms = 2
    actions = torch.tensor([[0.5], [-0.5]])
    by_hand = z.clone()
    by_hand[0] /= math.sqrt(25.0 / n)
    by_hand[1] /= 2.0
    expected = [q_net(torch.cat([by_hand, actions], 1)) for q_net in policy.critic.q_networks]
    for q, want in zip(policy.q_values(policy.critic, z, actions), expected):
        torch.testing.assert_close(q, want, rtol=1e-5, atol=1e-6)
    # without its scale: 7 z reads as z; the default reads it as it is
    torch.testing.assert_close(
        policy.min_q(policy.critic, 7.0 * z, actions), policy.min_q(policy.critic, z, actions)
    )
    default = tiny(critic_input="embedding").policy
    assert not torch.allclose(
        default.min_q(default.critic, 7.0 * z, actions), default.min_q(default.critic, z, actions)
    )


@pytest.mark.parametrize("algo", [RAPSAC, PixelSAC])
def test_trains_reaches_the_encoder_and_survives_save_load(algo, tmp_path):
    model = tiny(algo)
    before = [p.detach().clone() for p in model.policy.encoder.parameters()]
    model.learn(64)
    assert math.isfinite(model.logger.name_to_value["train/critic_loss"])
    assert any(not torch.equal(a, b) for a, b in zip(before, model.policy.encoder.parameters()))
    model.save(tmp_path / "m")
    loaded = algo.load(tmp_path / "m", device="cpu")
    assert loaded.policy.critic_input == "rms"
    obs = model.replay_buffer.sample(4).observations
    torch.testing.assert_close(loaded.policy.embed(obs), model.policy.embed(obs))


def test_unknown_critic_input_names_the_choices():
    with pytest.raises(
        ValueError, match=r"critic_input.*'embedding'.*'rms'.*'running_rms'.*'coordinate_rms'"
    ):
        tiny(critic_input="norm")


def test_running_rms_divides_every_state_by_one_scale_from_the_training_batches():
    policy = tiny(critic_input="running_rms").policy
    n = policy.critic.q_networks[0][0].in_features - 1
    assert float(policy.critic_ms) == 1.0  # the final LayerNorm's mean square at its initial gain
    batch = torch.full((4, n), 3.0)  # mean square 9
    policy.observe_embedding(batch)
    expected_ms = 0.99 * 1.0 + 0.01 * 9.0
    assert float(policy.critic_ms) == pytest.approx(expected_ms)
    z = torch.zeros(2, n)
    z[0, :2] = torch.tensor([3.0, 4.0])
    z[1] = 2.0
    actions = torch.tensor([[0.5], [-0.5]])
    by_hand = z / math.sqrt(expected_ms)  # one scale for both states: each keeps its own norm
    expected = [q_net(torch.cat([by_hand, actions], 1)) for q_net in policy.critic.q_networks]
    for q, want in zip(policy.q_values(policy.critic, z, actions), expected):
        torch.testing.assert_close(q, want, rtol=1e-5, atol=1e-6)
    # a constant for the gradient: z's gradient is the Q-networks' input gradient divided by the scale
    z.requires_grad_(True)
    policy.min_q(policy.critic, z, actions).sum().backward()
    q_in = torch.cat([by_hand, actions], 1).requires_grad_(True)
    torch.min(torch.cat([q_net(q_in) for q_net in policy.critic.q_networks], 1), 1)[0].sum().backward()
    torch.testing.assert_close(z.grad, q_in.grad[:, :n] / math.sqrt(expected_ms))


def test_coordinate_rms_divides_each_coordinate_by_its_own_scale_from_the_training_batches():
    policy = tiny(critic_input="coordinate_rms").policy
    n = policy.critic.q_networks[0][0].in_features - 1
    torch.testing.assert_close(policy.critic_ms, torch.ones(n))
    batch = torch.ones(2, n)
    batch[:, 0] = torch.tensor([3.0, -5.0])  # coordinate 0's mean square 17, every other's 1
    policy.observe_embedding(batch)
    expected_ms = torch.ones(n)
    expected_ms[0] = 0.99 * 1.0 + 0.01 * 17.0
    torch.testing.assert_close(policy.critic_ms, expected_ms)
    z = torch.zeros(2, n)
    z[0, :2] = torch.tensor([3.0, 4.0])
    z[1] = 2.0
    actions = torch.tensor([[0.5], [-0.5]])
    by_hand = z.clone()
    by_hand[:, 0] /= math.sqrt(0.99 + 0.17)  # only the coordinate that grew is scaled down
    expected = [q_net(torch.cat([by_hand, actions], 1)) for q_net in policy.critic.q_networks]
    for q, want in zip(policy.q_values(policy.critic, z, actions), expected):
        torch.testing.assert_close(q, want, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("critic_input", ["running_rms", "coordinate_rms"])
def test_running_scales_follow_training_and_are_saved(critic_input, tmp_path):
    model = tiny(RAPSAC, critic_input=critic_input)
    model.learn(64)
    obs = model.replay_buffer.sample(4).observations
    assert not torch.all(model.policy.critic_ms == 1.0)  # the training batches moved it
    model.save(tmp_path / "m")
    loaded = RAPSAC.load(tmp_path / "m", device="cpu")
    assert loaded.policy.critic_input == critic_input
    torch.testing.assert_close(loaded.policy.critic_ms, model.policy.critic_ms, rtol=0, atol=0)
    z = model.policy.embed(obs)
    actions = torch.zeros(4, 1)
    torch.testing.assert_close(
        loaded.policy.min_q(loaded.policy.critic, z, actions),
        model.policy.min_q(model.policy.critic, z, actions),
    )


@pytest.mark.parametrize("algo", ALGOS, ids=lambda a: a.__name__)
def test_every_metric_sac_reads_the_running_scale_by_default(algo):
    assert algo("CnnPolicy", TinyImageEnv(), **tiny_kwargs(algo)).policy.critic_input == "running_rms"


@pytest.mark.parametrize("preset", ["paper", "official"])
def test_the_literal_presets_feed_z_itself_unless_told_otherwise(preset):
    kwargs = tiny_kwargs(RAPSAC, preset=preset)
    assert RAPSAC("CnnPolicy", TinyImageEnv(), **kwargs).policy.critic_input == "embedding"
    kwargs["policy_kwargs"] = {**kwargs["policy_kwargs"], "critic_input": "running_rms"}
    assert RAPSAC("CnnPolicy", TinyImageEnv(), **kwargs).policy.critic_input == "running_rms"


@pytest.mark.parametrize("algo", [RAPSAC, PixelSAC])
def test_a_model_saved_while_the_critic_read_z_loads_as_it_was_saved(algo, tmp_path):
    old = tiny(algo, critic_input="embedding")
    old.learn(64)
    del old.policy_kwargs["critic_input"]  # as saved before the default changed: no key, no running scale
    old.save(tmp_path / "m")
    loaded = algo.load(tmp_path / "m", device="cpu")
    assert loaded.policy.critic_input == "embedding"
    z = old.policy.embed(old.replay_buffer.sample(4).observations)
    actions = torch.zeros(4, 1)
    torch.testing.assert_close(
        loaded.policy.min_q(loaded.policy.critic, z, actions), old.policy.min_q(old.policy.critic, z, actions)
    )


@pytest.mark.parametrize("critic_input", ["running_rms", "embedding"])
def test_the_shared_actor_reads_what_the_q_networks_read_when_training_and_acting(critic_input):
    kwargs = tiny_kwargs(RAPSAC)
    policy_kwargs = {**kwargs["policy_kwargs"], "critic_input": critic_input, "actor_encoder": "shared"}
    model = RAPSAC("CnnPolicy", TinyImageEnv(), **{**kwargs, "policy_kwargs": policy_kwargs})
    model.learn(64)
    policy, obs = model.policy, model.replay_buffer.sample(4).observations
    trunk, z = (t.detach() for t in policy.trunk_and_embed(obs))
    scale = 1.0
    if critic_input == "running_rms":
        assert float(policy.critic_ms) != 1.0  # training moved the running scale
        scale = math.sqrt(float(policy.critic_ms) + 1e-6)
    torch.testing.assert_close(policy.actor_features(trunk, z), z / scale)
    with torch.no_grad():  # the acting path: the actor's mean action from the same features
        mean_by_hand = policy.actor.dist_params_from_features(z / scale)[0]
        mean = policy.actor.get_action_dist_params(obs)[0]
    torch.testing.assert_close(mean, mean_by_hand)
