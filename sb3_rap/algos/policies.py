"""Policies for pixel SAC with one encoder trained by the critic (and an auxiliary loss).

The SAC-AE / DBC / DrQ / RAP convention: a single encoder phi is shared by actor and critic;
the critic loss and the auxiliary loss train it, the actor sees detached features. The target
critic has its own target encoder phi_bar, soft-updated with its own rate (tau_phi).
``actor_encoder="tied"`` (the released code's wiring, the default) gives the actor its own
Linear -> LayerNorm head over the critic's trunk (the conv layers), trained by the actor loss;
``"shared"`` gives the actor what the Q-networks read of the critic's embedding phi(s) (``critic_input``),
detached.
``critic_input="running_rms"`` (the default, ours: docs/learning.md sections 1au-1aw) gives the Q-networks
z over one running rms shared by every state, which takes out the embedding's global growth and keeps each
state's scale; ``"embedding"`` gives them z itself (the paper's and the released code's, RAPSAC's presets
"paper" and "official"); ``"rms"`` z / rms(z), the embedding without its scale (an option, section 1ae);
``"coordinate_rms"`` each coordinate of z over its own running rms (an option, section 1az: the RAP term
stretches one coordinate, and one scale for all then shrinks the others). The objective and the
diagnostics read z itself.
SB3's ``share_features_extractor=True`` does the opposite (only the actor trains the shared
extractor), so the wiring is owned here.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any, ClassVar

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.sac.policies import Actor, SACPolicy
from torch import nn

from sb3_rap.nn.encoders import PixelEncoder, TiedActorEncoder, TrunkEncoder, VectorEncoder
from sb3_rap.nn.running_mean import update_running_mean
from sb3_rap.validation import POLICY_RULES, Rule, as_pair, check_call

# Table 2: actor log-std bounds.
LOG_STD_BOUNDS = (-10.0, 2.0)
RMS_EPS = 1e-6  # in rms(z) of critic_input="rms", as LayerNorm's eps: no division by a zero embedding
RUNNING_INPUTS = ("running_rms", "coordinate_rms")  # the critic inputs over a running mean square


@contextlib.contextmanager
def _one_thread() -> Iterator[None]:
    """torch's CPU ops on one thread inside, the previous thread count restored after."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    try:
        yield
    finally:
        th.set_num_threads(threads)


class BoundedActor(Actor):
    """SAC actor whose log-std is squashed into ``log_std_bounds`` by a tanh (SAC-AE convention),
    and that can act from precomputed features (``*_from_features``) so training reuses one
    encoder pass."""

    def __init__(
        self, *args: Any, log_std_bounds: tuple[float, float] = LOG_STD_BOUNDS, **kwargs: Any
    ) -> None:
        super().__init__(*args, **kwargs)
        if kwargs.get("use_sde", False):
            raise ValueError("gSDE (use_sde=True) is not supported by the metric SAC policies")
        self.log_std_bounds = tuple(log_std_bounds)
        # what the actor reads of its extractor's output when acting (a function held outside the
        # module tree: the policy's critic_features for actor_encoder="shared"); None: the output itself
        self.reads: tuple[Callable[[th.Tensor], th.Tensor]] | None = None

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "log_std_bounds": self.log_std_bounds}

    def dist_params_from_features(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        latent_pi = self.latent_pi(features)
        low, high = self.log_std_bounds
        # SB3 types log_std as its gSDE parameter; without gSDE (refused) it is a Linear, as SB3 ignores too
        log_std = low + 0.5 * (high - low) * (th.tanh(self.log_std(latent_pi)) + 1.0)  # type: ignore[operator]
        return self.mu(latent_pi), log_std

    def get_action_dist_params(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor, dict[str, th.Tensor]]:
        features = self.extract_features(obs, self.features_extractor)
        if self.reads is not None:
            features = self.reads[0](features)
        mean, log_std = self.dist_params_from_features(features)
        return mean, log_std, {}

    def action_log_prob_from_features(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Reparameterised action and its log-probability, shape (B, |A|) and (B, 1), in float32."""
        mean, log_std = self.dist_params_from_features(features)
        # SB3 types action_dist as its gSDE distribution; without gSDE it is the squashed Gaussian
        actions, log_prob = self.action_dist.log_prob_from_params(mean.float(), log_std.float())  # type: ignore[call-arg]
        return actions, log_prob.reshape(-1, 1)


class MetricSACPolicy(SACPolicy):
    """SAC policy with one encoder shared by actor and critic (see module docstring).

    :param observation_space: observation space
    :param action_space: continuous action space
    :param lr_schedule: learning-rate schedule (critic, encoder and actor)
    :param net_arch: hidden layers of actor and Q-networks; ``[1024, 1024]`` gives App. B.3's
        3 fully connected layers of width 1024
    :param activation_fn: activation of the MLPs
    :param log_std_bounds: actor log-std range (Table 2: [-10, 2])
    :param features_extractor_class: the encoder class
    :param features_extractor_kwargs: its keyword arguments
    :param normalize_images: divide uint8 images by 255; False takes images as they are (float images
        included, SB3's convention)
    :param optimizer_class: optimiser of actor and critic
    :param optimizer_kwargs: its keyword arguments (no learning rate); None gives Adam ``fused=True``
        (one kernel per step instead of a loop over tensors: ~6x faster steps on CPU)
    :param n_critics: number of Q-networks (clipped double Q: 2)
    :param actor_encoder: "tied" (the released code's, default): the actor's own Linear -> LayerNorm head
        over the critic's trunk, read without gradient; "shared": the critic's embedding as the Q-networks
        read it (``critic_input``), detached
    :param critic_input: what the Q-networks read: "running_rms" (z over the running rms of the training
        batches' z, one scale for every state; default), "coordinate_rms" (each coordinate of z over its own
        running rms), "embedding" (z) or "rms" (z / rms(z) per state)
    """

    argument_rules: ClassVar[dict[str, Rule]] = POLICY_RULES
    actor: BoundedActor
    encoder: BaseFeaturesExtractor
    encoder_target: BaseFeaturesExtractor
    critic_ms: th.Tensor  # a buffer, with critic_input="running_rms" (a scalar) or "coordinate_rms" (n,) only

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        log_std_bounds: tuple[float, float] = LOG_STD_BOUNDS,
        features_extractor_class: type[BaseFeaturesExtractor] = PixelEncoder,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 2,
        actor_encoder: str = "tied",
        critic_input: str = "running_rms",
        **sac_kwargs: Any,
    ) -> None:
        check_call(MetricSACPolicy, self, locals())
        self.actor_encoder = actor_encoder
        self.critic_input = critic_input
        if not normalize_images and issubclass(features_extractor_class, PixelEncoder):
            # SB3's convention (as for its NatureCNN): images taken as they are, float ones included
            features_extractor_kwargs = {**(features_extractor_kwargs or {}), "normalized_image": True}
        self.log_std_bounds = as_pair(log_std_bounds)
        if optimizer_kwargs is None and optimizer_class is th.optim.Adam:
            optimizer_kwargs = {"fused": True}
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=[1024, 1024] if net_arch is None else net_arch,
            activation_fn=activation_fn,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            n_critics=n_critics,
            share_features_extractor=True,
            **sac_kwargs,
        )

    def _build(self, lr_schedule: Schedule) -> None:
        # The critic computes its features with gradient: it trains the encoder.
        self.critic_kwargs["share_features_extractor"] = False
        self.encoder = self.make_features_extractor()
        self.encoder_target = self.make_features_extractor()
        self.encoder_target.load_state_dict(self.encoder.state_dict())
        self.encoder_target.requires_grad_(False)

        if self.actor_encoder == "tied":
            if not isinstance(self.encoder, TrunkEncoder):
                raise ValueError(
                    f"actor_encoder='tied' needs a TrunkEncoder (a trunk() and a head, as PixelEncoder and "
                    f"VectorEncoder are); {type(self.encoder).__name__} is not. Derive it from "
                    "sb3_rap.nn.encoders.TrunkEncoder, or pass actor_encoder='shared' (the actor reads the "
                    "critic's embedding)."
                )
            self.actor = self.make_actor(features_extractor=TiedActorEncoder(self.encoder))
            actor_parameters = list(self.actor.parameters())  # its head and MLP; the trunk is the critic's
        else:
            self.actor = self.make_actor(features_extractor=self.encoder)
            self.actor.reads = (self.critic_features,)
            actor_parameters = [
                p for name, p in self.actor.named_parameters() if not name.startswith("features_extractor.")
            ]
        # type[Optimizer] has no lr; every optimiser class takes it (SB3 ignores the same)
        self.actor.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            actor_parameters, lr=lr_schedule(1), **self.optimizer_kwargs
        )

        self.critic = self.make_critic(features_extractor=self.encoder)
        # Q-heads and the encoder: the critic loss (and the auxiliary loss) train both
        self.critic.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.critic.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

        self.critic_target = self.make_critic(features_extractor=self.encoder_target)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.set_training_mode(False)
        if self.critic_input in RUNNING_INPUTS:
            # mean square of z over training batches, as the objectives' moments; it starts at 1, the final
            # LayerNorm's at its initial gain (so never the "nothing seen" of update_running_mean)
            shape = () if self.critic_input == "running_rms" else (self.encoder.features_dim,)
            self.register_buffer("critic_ms", th.ones(shape))

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> BoundedActor:
        kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return BoundedActor(**kwargs, log_std_bounds=self.log_std_bounds).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {
            **super()._get_constructor_parameters(),
            "log_std_bounds": self.log_std_bounds,
            "actor_encoder": self.actor_encoder,
            "critic_input": self.critic_input,
        }

    def embed(self, observations: th.Tensor, target: bool = False) -> th.Tensor:
        """phi(s), or phi_bar(s) with ``target``. uint8 images are scaled to [0, 1] in one pass straight
        into the encoder's channels-last layout, and in the autocast dtype when autocast is on
        (SB3's ``preprocess_obs`` gives the same values in more passes: cast, divide, relayout)."""
        encoder = self.encoder_target if target else self.encoder
        return encoder(self._encoder_input(observations))

    def trunk_and_embed(self, observations: th.Tensor, target: bool = False) -> tuple[th.Tensor, th.Tensor]:
        """The trunk's output h and the embedding z = head(h), of phi (or phi_bar with ``target``); an
        encoder that is no ``TrunkEncoder`` (only ``actor_encoder="shared"`` takes one) gives z twice."""
        encoder = self.encoder_target if target else self.encoder
        if not isinstance(encoder, TrunkEncoder):
            z = encoder(self._encoder_input(observations))
            return z, z
        trunk = encoder.trunk(self._encoder_input(observations))
        return trunk, encoder.head(trunk)

    def actor_features(self, trunk: th.Tensor, z: th.Tensor) -> th.Tensor:
        """The actor's input from one encoder pass: its own head on the detached trunk output
        (``actor_encoder="tied"``), or the Q-networks' input from the detached embedding (``"shared"``)."""
        if isinstance(own := self.actor.features_extractor, TiedActorEncoder):
            return own.head(trunk.detach())
        return self.critic_features(z.detach())

    def _encoder_input(self, observations: th.Tensor) -> th.Tensor:
        if self.normalize_images and observations.dtype == th.uint8 and observations.dim() == 4:
            device = observations.device.type
            dtype = th.get_autocast_dtype(device) if th.is_autocast_enabled(device) else th.float32
            return observations.to(dtype=dtype, memory_format=th.channels_last).div_(255.0)
        scaled = preprocess_obs(observations, self.observation_space, self.normalize_images)
        assert isinstance(scaled, th.Tensor)  # Dict observation spaces are refused at construction
        return scaled

    def critic_features(self, z: th.Tensor) -> th.Tensor:
        """What the Q-networks read of the embedding z, as ``critic_input`` says."""
        if self.critic_input == "rms":
            return z / z.float().pow(2).mean(1, keepdim=True).add(RMS_EPS).sqrt().to(z.dtype)
        if self.critic_input in RUNNING_INPUTS:
            return z / self.critic_ms.add(RMS_EPS).sqrt().to(z.dtype)
        return z

    def q_values(self, critic: ContinuousCritic, features: th.Tensor, actions: th.Tensor) -> list[th.Tensor]:
        """Q-values of each Q-network from precomputed features z (no encoder pass), read as
        ``critic_input`` says."""
        features = self.critic_features(features)
        q_input = th.cat([features, actions.to(features.dtype)], dim=1)
        return [q_net(q_input).float() for q_net in critic.q_networks]

    def observe_embedding(self, z: th.Tensor) -> None:
        """One training batch's phi(s) into the running mean square that ``critic_input="running_rms"``
        (over every coordinate) or ``"coordinate_rms"`` (per coordinate) divides by (a constant for the
        gradient); nothing for the other inputs."""
        if self.critic_input in RUNNING_INPUTS:
            square = z.detach().float().pow(2)
            update_running_mean(
                self.critic_ms, square.mean() if self.critic_input == "running_rms" else square.mean(0)
            )

    def min_q(self, critic: ContinuousCritic, features: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Clipped double Q: the minimum over the Q-networks, (B, 1)."""
        return th.min(th.cat(self.q_values(critic, features, actions), dim=1), dim=1, keepdim=True)[0]

    def set_training_mode(self, mode: bool) -> None:
        super().set_training_mode(mode)
        self.encoder_target.train(False)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        """SAC's action. One observation on the CPU (acting, evaluation) is computed on one thread: at
        batch 1 the encoder's work is too small to share, and a second thread costs more than it
        brings, by far when the cores are busy (docs/benchmarks.md, whole training runs)."""
        if (
            not isinstance(observation, th.Tensor)
            or observation.device.type != "cpu"
            or observation.shape[0] != 1
        ):
            return super()._predict(observation, deterministic)
        with _one_thread():
            return super()._predict(observation, deterministic)


class MetricCnnPolicy(MetricSACPolicy):
    """Metric SAC policy for images: the paper's conv encoder (``PixelEncoder``)."""


class MetricMlpPolicy(MetricSACPolicy):
    """Metric SAC policy for vector observations: an MLP encoder with the same embedding head."""

    def __init__(
        self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = VectorEncoder, **kwargs: Any
    ):
        # args are the leading positional ones (spaces, schedule), never features_extractor_class
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)  # type: ignore[misc]
