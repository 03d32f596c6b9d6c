"""State encoders phi: observation -> R^n (paper App. B.3, Table 2)."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from itertools import pairwise
from typing import Any, ClassVar

import gymnasium as gym
import torch
import torch.nn.functional as F
from stable_baselines3.common.preprocessing import get_flattened_obs_dim, is_image_space
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sb3_rap.validation import PIXEL_ENCODER_RULES, VECTOR_ENCODER_RULES, Rule, check_call

# Table 2 columns: DMC / Robosuite use the first, the 420x84 driving view the second.
PAPER_CONV: dict[str, Any] = dict(kernels=(3, 3, 3, 3), channels=32, strides=(2, 1, 1, 1))
DRIVING_CONV: dict[str, Any] = dict(kernels=(5, 3, 3, 3), channels=64, strides=(2, 2, 2, 2))


class TrunkEncoder(BaseFeaturesExtractor):
    """An encoder in two parts: ``trunk`` (conv layers or hidden layers) then ``head`` (Linear -> n ->
    LayerNorm), so that the actor can put its own head on the same trunk (``TiedActorEncoder``)."""

    head: nn.Sequential

    def trunk(self, observations: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(observations))

    def head_fixed_norm_affine(self, trunk: torch.Tensor) -> torch.Tensor:
        """``head(trunk)``, the same values, with the final LayerNorm's gain and bias taken as constants:
        a loss on it trains the Linear and the trunk, not the LayerNorm's affine parameters."""
        linear, norm = self.head[0], self.head[1]
        assert isinstance(norm, nn.LayerNorm)  # both encoders' heads are Linear -> LayerNorm
        return F.layer_norm(
            linear(trunk), norm.normalized_shape, norm.weight.detach(), norm.bias.detach(), norm.eps
        )


class PixelEncoder(TrunkEncoder):
    """The paper's conv stack: conv layers with ReLU, then Linear -> ``features_dim`` -> LayerNorm.

    Input is a channel-first uint8 image (stacked frames, e.g. 9x84x84), scaled to [0, 1] by the
    policy (SB3's ``normalize_images``). The convolutions run in channels-last memory format
    (same values, ~1.5x faster forward+backward with oneDNN on CPU).

    :param observation_space: channel-first image space
    :param features_dim: size n of the embedding (100 in the paper)
    :param kernels: kernel size of each conv layer
    :param channels: output channels of every conv layer
    :param strides: stride of each conv layer
    :param normalized_image: the images are taken as they are (the policy's ``normalize_images=False``):
        any dtype and range, e.g. float images already scaled
    """

    argument_rules: ClassVar[dict[str, Rule]] = PIXEL_ENCODER_RULES

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        features_dim: int = 100,
        kernels: Sequence[int] = PAPER_CONV["kernels"],
        channels: int = PAPER_CONV["channels"],
        strides: Sequence[int] = PAPER_CONV["strides"],
        normalized_image: bool = False,
    ) -> None:
        check_call(PixelEncoder, self, locals())
        if not is_image_space(observation_space, check_channels=False, normalized_image=True):
            raise ValueError(
                f"PixelEncoder (CnnPolicy) needs a channel-first image observation space (a Box of shape "
                f"(C, H, W)), got {observation_space}. Use 'MlpPolicy' for vector observations."
            )
        if not normalized_image and not is_image_space(observation_space, check_channels=False):
            raise ValueError(
                f"PixelEncoder (CnnPolicy) got images that are not uint8 in [0, 255] ({observation_space}), "
                "which the policy would divide by 255. Give uint8 images, or take the images as they are "
                "(already scaled) with policy_kwargs=dict(normalize_images=False), as in SB3."
            )
        if len(kernels) != len(strides):
            raise ValueError(
                f"kernels {tuple(kernels)} and strides {tuple(strides)} must have the same length"
            )
        super().__init__(observation_space, features_dim)
        in_channels, height, width = observation_space.shape
        out_h, out_w = height, width
        for k, s in zip(kernels, strides):
            out_h, out_w = (out_h - k) // s + 1, (out_w - k) // s + 1
        if out_h < 1 or out_w < 1:
            raise ValueError(
                f"image {height}x{width} is too small for the encoder (kernels {tuple(kernels)}, strides "
                f"{tuple(strides)}): the conv output would be {out_h}x{out_w}. Render larger images or "
                f"pass smaller kernels/strides in policy_kwargs['features_extractor_kwargs']."
            )
        layers: list[nn.Module] = []
        for i, (k, s) in enumerate(zip(kernels, strides)):
            layers += [nn.Conv2d(in_channels if i == 0 else channels, channels, k, stride=s), nn.ReLU()]
        convs = nn.Sequential(*layers, nn.Flatten())
        # Module.to takes memory_format at run time; torch's overloads of it leave it out
        self.convs = convs.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        self.head = nn.Sequential(
            nn.Linear(channels * out_h * out_w, features_dim), nn.LayerNorm(features_dim)
        )

    def trunk(self, observations: torch.Tensor) -> torch.Tensor:
        """The conv stack's flattened output, before ``head`` (what the actor's own head reads)."""
        return self.convs(observations.contiguous(memory_format=torch.channels_last))


class VectorEncoder(TrunkEncoder):
    """Encoder for vector observations (``MlpPolicy``): MLP with ReLU, then Linear -> n -> LayerNorm,
    so state-based tasks get the same embedding space and losses as pixel ones.

    :param observation_space: a Box of vectors
    :param features_dim: size n of the embedding
    :param hidden: sizes of the hidden layers before the output Linear
    """

    argument_rules: ClassVar[dict[str, Rule]] = VECTOR_ENCODER_RULES

    def __init__(
        self, observation_space: gym.Space, features_dim: int = 100, hidden: Sequence[int] = (256,)
    ) -> None:
        check_call(VectorEncoder, self, locals())
        if not isinstance(observation_space, gym.spaces.Box) or is_image_space(
            observation_space, check_channels=False
        ):
            raise ValueError(
                f"MlpPolicy's VectorEncoder needs a Box of vectors, got {observation_space}. "
                f"Use 'CnnPolicy' for images (or flatten Dict spaces with gymnasium.wrappers.FlattenObservation)."
            )
        super().__init__(observation_space, features_dim)
        sizes = [get_flattened_obs_dim(observation_space), *hidden]
        layers: list[nn.Module] = [nn.Flatten()]
        for a, b in pairwise(sizes):
            layers += [nn.Linear(a, b), nn.ReLU()]
        self.body = nn.Sequential(*layers)
        self.head = nn.Sequential(nn.Linear(sizes[-1], features_dim), nn.LayerNorm(features_dim))

    def trunk(self, observations: torch.Tensor) -> torch.Tensor:
        """The hidden layers' output, before ``head`` (what the actor's own head reads)."""
        return self.body(observations.float())


class TiedActorEncoder(BaseFeaturesExtractor):
    """The actor's encoder of the released code (SAC-AE's wiring): the critic's trunk (its conv layers,
    tied, i.e. the same weights) read without gradient, then a Linear -> LayerNorm head of its own that
    the actor loss trains. Only the critic and the auxiliary loss train the trunk.

    The trunk is held by reference, not as a submodule: its parameters stay the critic's (one copy in
    ``state_dict``, none in the actor's optimiser).

    :param encoder: the critic's encoder
    """

    def __init__(self, encoder: TrunkEncoder) -> None:
        super().__init__(encoder._observation_space, encoder.features_dim)
        self._critic_encoder = (encoder,)
        self.head = copy.deepcopy(encoder.head)
        for module in self.head.modules():
            if isinstance(module, (nn.Linear, nn.LayerNorm)):
                module.reset_parameters()

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            features = self._critic_encoder[0].trunk(observations)
        return self.head(features)
