"""Weight initialisation (the released code's, RAP_SPEC.md 3b) and its use by every MetricSAC."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from conftest import TinyImageEnv
from peers_helpers import ALGOS, tiny_kwargs
from sb3_rap.nn.init import initialise, orthogonal_init


def test_linear_is_orthogonal_with_zero_bias():
    layer = nn.Linear(6, 4)
    orthogonal_init(layer)
    torch.testing.assert_close(layer.weight @ layer.weight.T, torch.eye(4), atol=1e-5, rtol=0)
    assert torch.count_nonzero(layer.bias) == 0


def test_conv_is_delta_orthogonal_with_relu_gain():
    conv = nn.Conv2d(3, 8, 3)
    orthogonal_init(conv)
    centre = conv.weight[:, :, 1, 1]
    off_centre = conv.weight.clone()
    off_centre[:, :, 1, 1] = 0
    assert torch.count_nonzero(off_centre) == 0
    # 8 x 3 centre with orthonormal columns times the ReLU gain sqrt(2)
    torch.testing.assert_close(centre.T @ centre, 2.0 * torch.eye(3), atol=1e-5, rtol=0)
    assert torch.count_nonzero(conv.bias) == 0


def test_torch_init_leaves_the_weights_alone_and_unknown_is_refused():
    layer = nn.Linear(3, 3)
    before = layer.weight.detach().clone()
    initialise(layer, "torch")
    assert torch.equal(before, layer.weight)
    with pytest.raises(ValueError, match="weight_init must be one of"):
        initialise(layer, "xavier")


@pytest.mark.parametrize("algo", ALGOS)
def test_every_metric_sac_starts_orthogonal_with_targets_equal_to_the_online_nets(algo):
    model = algo("CnnPolicy", TinyImageEnv(), **tiny_kwargs(algo))
    policy = model.policy
    first_conv = policy.encoder.convs[0]
    assert torch.count_nonzero(first_conv.bias) == 0
    assert torch.count_nonzero(first_conv.weight[:, :, 0, 0]) == 0  # off-centre taps are 0
    for online, target in zip(policy.encoder.parameters(), policy.encoder_target.parameters()):
        assert torch.equal(online, target)
    for online, target in zip(policy.critic.parameters(), policy.critic_target.parameters()):
        assert torch.equal(online, target)
    if model.objective is not None:
        for name, module in model.objective.named_modules():
            if isinstance(module, nn.Linear):
                assert torch.count_nonzero(module.bias) == 0, name


def test_weight_init_torch_keeps_pytorch_defaults_and_is_saved(tmp_path):
    from sb3_rap import RAPSAC

    model = RAPSAC("CnnPolicy", TinyImageEnv(), weight_init="torch", **tiny_kwargs(RAPSAC))
    assert torch.count_nonzero(model.policy.encoder.convs[0].weight[:, :, 0, 0]) > 0
    model.save(tmp_path / "m")
    assert RAPSAC.load(tmp_path / "m", device="cpu").weight_init == "torch"
    with pytest.raises(ValueError, match="weight_init"):
        RAPSAC("CnnPolicy", TinyImageEnv(), weight_init="he", **tiny_kwargs(RAPSAC))
