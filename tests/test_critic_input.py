"""``critic_input="rms"``: the Q-networks read z / rms(z) (docs/learning.md section 1ae)."""

import math

import pytest
import torch

from conftest import TinyImageEnv
from peers_helpers import tiny_kwargs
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
    with pytest.raises(ValueError, match=r"critic_input.*'embedding'.*'rms'"):
        tiny(critic_input="norm")
