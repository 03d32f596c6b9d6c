"""MetricSAC: pixel SAC whose one encoder is trained by the critic loss plus an auxiliary objective.

RAPSAC, MICoSAC, DBCSAC, DrQSAC and PixelSAC are this class with a different ``_make_objective``
(or augmentation); the update lives here only.
"""

from __future__ import annotations

import contextlib
from collections import defaultdict
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import maybe_make_env
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule, TensorDict
from stable_baselines3.common.utils import polyak_update

from sb3_rap.algos.policies import BoundedActor, MetricCnnPolicy, MetricMlpPolicy, MetricSACPolicy
from sb3_rap.buffers import FrameStackReplayBuffer
from sb3_rap.nn.encoders import TrunkEncoder
from sb3_rap.nn.init import initialise
from sb3_rap.nn.precision import uses_bf16
from sb3_rap.objectives.base import AuxiliaryObjective, MetricBatch
from sb3_rap.validation import (
    ALGORITHM_RULES,
    Rule,
    check_call,
    check_observation_space,
    check_policy,
    check_policy_kwargs,
)

SelfMetricSAC = TypeVar("SelfMetricSAC", bound="MetricSAC")


class MetricSAC(SAC):
    """Soft Actor-Critic from pixels with a shared encoder (paper App. B) and an optional
    auxiliary representation objective. Defaults are the DMC column of Table 2.

    One gradient step (Algorithm 1):

    1. encode the batch once: ``z = phi(s)`` with gradient, ``z' = phi_bar(s')`` without;
    2. critic: clipped double-Q TD loss on ``z``, stepped by the critic's Adam (Q-heads and encoder);
       the auxiliary loss on the same ``z``, stepped by its own Adam (encoder and auxiliary heads).
       Both gradients are taken at the same parameters, so each loss keeps its own Adam
       normalisation, as with the separate updates of Algorithm 1;
    3. every ``actor_update_interval`` steps: actor on the same pass, detached (its own head over the
       trunk, or ``z`` itself; the policy's ``actor_encoder``), against the updated Q-heads, then the
       entropy coefficient alpha;
    4. every ``target_update_interval`` steps: Q-heads soft update with ``tau`` (tau_Q) and the
       target encoder with ``encoder_tau`` (tau_phi).

    :param policy: "CnnPolicy" (the paper's conv encoder), "MlpPolicy" (vector observations) or a class
    :param env: environment or its id; needs a continuous (Box) action space
    :param learning_rate: Adam learning rate of Q-heads, encoder, actor and auxiliary heads
    :param buffer_size: replay capacity
    :param learning_starts: environment steps collected before the first update
    :param batch_size: minibatch size
    :param tau: soft-update rate of the target Q-heads (tau_Q)
    :param encoder_tau: soft-update rate of the target encoder (tau_phi)
    :param gamma: discount factor
    :param train_freq: update the model every ``train_freq`` steps (or ``(n, "episode")``)
    :param gradient_steps: gradient steps per update (-1: as many as environment steps)
    :param action_noise: extra exploration noise (SB3)
    :param replay_buffer_class: replay buffer class; None picks ``FrameStackReplayBuffer`` (each frame
        stored once) for frame-stacked images and SB3's ``ReplayBuffer`` otherwise
    :param replay_buffer_kwargs: its keyword arguments (``frame_channels``: channels per frame, 3)
    :param optimize_memory_usage: SB3's memory-saving buffer variant
    :param n_steps: n-step returns (SB3)
    :param ent_coef: entropy coefficient alpha; "auto" or "auto_<init>" learns it
    :param ent_coef_learning_rate: Adam learning rate of log alpha (Table 2: 1e-4)
    :param target_update_interval: gradient steps between target updates (Table 2: 2 for DMC)
    :param actor_update_interval: gradient steps between actor and alpha updates (Table 2: 2 for DMC)
    :param target_entropy: target entropy of the alpha loss; "auto" is -|A|
    :param aux_update: "separate" (default, Algorithm 1): the auxiliary loss steps the encoder with an
        Adam of its own, at the cost of a second backward pass through the encoder; "joint": the
        auxiliary loss is added to the critic loss and both go through one backward and the
        critic's Adam (cheaper; the loss weights then set the encoder's mix, and a loss of a much
        larger scale dominates its normalised steps). RAPSAC's presets choose it (docs/learning.md 1i)
    :param critic_loss: "mse" (paper) or "huber" (the released code)
    :param max_grad_norm: clip the critic/encoder gradient norm (None: no clipping)
    :param mixed_precision: run the forward passes under bf16 autocast (fp32 is the reference);
        "auto": bf16 where the device computes it natively (a CPU with AMX or AVX512-BF16, CUDA with
        bf16), fp32 elsewhere, decided again on the machine that loads the model
    :param weight_init: "orthogonal" (default, the released RAP code's: orthogonal Linear,
        delta-orthogonal Conv2d, zero biases, for the policy and the objective's heads) or "torch"
        (PyTorch's defaults)
    :param initial_updates: gradient steps of the first training call, when ``learning_starts`` is
        reached (at least ``gradient_steps``): 0 (default) gives SB3's ``gradient_steps`` alone; -1 is
        the released code's start, as many as ``learning_starts`` at once (on the pixel Pendulum it made
        RAP and PixelSAC end lower: docs/learning.md 1e)
    :param objective_trains_norm_affine: the auxiliary loss's gradient reaches the gain and bias of the
        encoder's final LayerNorm (default, as in the paper and the released code); False: only the critic
        trains them, and the auxiliary loss trains the rest of the encoder (docs/learning.md 1x)
    :param objective_trains_trunk: the auxiliary loss's gradient reaches the encoder's trunk (the conv
        layers; default, as in the paper and the released code); False: only the critic trains the trunk,
        and the auxiliary loss trains the head (Linear -> LayerNorm) over it (docs/learning.md 1y)
    :param stats_window_size: episodes averaged in the rollout logs
    :param tensorboard_log: tensorboard log folder
    :param policy_kwargs: policy keyword arguments
    :param verbose: 0, 1 or 2
    :param seed: random seed
    :param device: "cpu", "cuda" or "auto"
    :param _init_setup_model: build the networks at construction
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "CnnPolicy": MetricCnnPolicy,
        "MlpPolicy": MetricMlpPolicy,
    }
    argument_rules: ClassVar[dict[str, Rule]] = ALGORITHM_RULES
    policy: MetricSACPolicy
    actor: BoundedActor
    objective: AuxiliaryObjective | None
    objective_optimizer: th.optim.Optimizer | None

    # Augmentation hook (DrQ): obs copies for the Q loss (M) and next-obs copies for the target (K).
    n_augmentations: int = 1

    def __init__(
        self,
        policy: str | type[MetricSACPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 5e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 1000,
        batch_size: int = 128,
        tau: float = 0.01,
        encoder_tau: float = 0.05,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        ent_coef: str | float = "auto_0.1",
        ent_coef_learning_rate: float = 1e-4,
        target_update_interval: int = 2,
        actor_update_interval: int = 2,
        target_entropy: str | float = "auto",
        aux_update: str = "separate",
        critic_loss: str = "mse",
        max_grad_norm: float | None = None,
        mixed_precision: bool | str = False,
        weight_init: str = "orthogonal",
        initial_updates: int = 0,
        objective_trains_norm_affine: bool = True,
        objective_trains_trunk: bool = True,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        # every argument (policy_kwargs included) is checked before the env, buffer or networks are made
        check_call(MetricSAC, self, locals())
        owner = type(self).__name__
        check_policy_kwargs(owner, check_policy(owner, policy, self.policy_aliases), policy_kwargs or {})
        if env is not None:
            env = maybe_make_env(env, verbose)
            check_observation_space(owner, env.observation_space)
            _check_action_space(owner, env.action_space)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            n_steps=n_steps,
            ent_coef=ent_coef,
            target_update_interval=target_update_interval,
            target_entropy=target_entropy,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.encoder_tau = encoder_tau
        self.ent_coef_learning_rate = ent_coef_learning_rate
        self.actor_update_interval = actor_update_interval
        self.aux_update = aux_update
        self.critic_loss = critic_loss
        self.max_grad_norm = max_grad_norm
        self.mixed_precision = mixed_precision
        self.weight_init = weight_init
        self.initial_updates = initial_updates
        self.objective_trains_norm_affine = objective_trains_norm_affine
        self.objective_trains_trunk = objective_trains_trunk
        self.objective = None
        self.objective_optimizer = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ set-up
    def _setup_model(self) -> None:
        if self.replay_buffer_class is None and self._stores_frames_once():
            self.replay_buffer_class = FrameStackReplayBuffer
        super()._setup_model()
        initialise(self.policy, self.weight_init)
        for flag in ("objective_trains_norm_affine", "objective_trains_trunk"):
            if not getattr(self, flag) and not isinstance(self.policy.encoder, TrunkEncoder):
                raise ValueError(
                    f"{flag}=False needs an encoder with a trunk and a Linear -> LayerNorm head "
                    f"(PixelEncoder, VectorEncoder), got {type(self.policy.encoder).__name__}. Keep the "
                    f"default (True) with a features extractor of your own."
                )
        # the targets start as copies of the re-initialised online networks (encoder included)
        self.policy.critic_target.load_state_dict(self.policy.critic.state_dict())
        if self.ent_coef_optimizer is not None:
            assert self.log_ent_coef is not None  # SB3 makes that optimiser for it
            self.ent_coef_optimizer = th.optim.Adam([self.log_ent_coef], lr=self.ent_coef_learning_rate)
        self.objective = self._make_objective()
        if self.objective is not None:
            initialise(self.objective, self.weight_init)
            self.objective = self.objective.to(self.device)
        self.objective_optimizer = None
        if self.objective is not None and self._objective_parameters():
            # Algorithm 1 step 8 (and steps 6-7): its own Adam over the encoder and the heads, beside the
            # critic's Adam over Q-heads and encoder (Table 2's encoder rate equals the Q-networks', so both take
            # learning_rate); with aux_update="joint" the heads only (the critic's Adam steps the encoder)
            # (type[Optimizer] has no lr, which every optimiser class takes: as in MetricSACPolicy._build)
            self.objective_optimizer = self.policy.optimizer_class(  # type: ignore[call-arg]
                self._objective_parameters(), lr=self.lr_schedule(1), **self.policy.optimizer_kwargs
            )

    def _objective_parameters(self) -> list[th.nn.Parameter]:
        assert self.objective is not None
        heads = list(self.objective.parameters())
        return heads if self.aux_update == "joint" else [*self.policy.encoder.parameters(), *heads]

    def _stores_frames_once(self) -> bool:
        """Frame-stacked channel-first images (n_stack >= 2 frames of ``frame_channels``) go to the
        ``FrameStackReplayBuffer``; n-step returns and SB3's memory variant keep SB3's buffers."""
        channels = self.replay_buffer_kwargs.get("frame_channels", 3)
        space = self.observation_space
        return (
            self.n_steps == 1
            and not self.optimize_memory_usage
            and isinstance(space, spaces.Box)  # as is_image_space checks
            and is_image_space(space, check_channels=False)
            and space.shape[0] % channels == 0
            and space.shape[0] // channels >= 2
        )

    def _make_objective(self) -> AuxiliaryObjective | None:
        """The auxiliary objective on the shared encoder; None for plain pixel SAC."""
        return None

    @property
    def features_dim(self) -> int:
        return self.policy.encoder.features_dim

    @property
    def action_dim(self) -> int:
        assert self.action_space.shape is not None  # a Box (_check_action_space)
        return int(np.prod(self.action_space.shape))

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        if self.objective is not None:
            state_dicts.append("objective")
        if self.objective_optimizer is not None:
            state_dicts.append("objective_optimizer")
        return state_dicts, variables

    def set_parameters(
        self,
        load_path_or_dict: str | TensorDict,
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        """SB3's, after ``_match_saved``: a model saved before one of its options existed is first
        rebuilt in the form it was saved in."""
        params: dict[str, Any]
        if isinstance(load_path_or_dict, dict):
            params = load_path_or_dict
        else:
            _, params, _ = load_from_zip_file(load_path_or_dict, device=device, load_data=False)
        self._match_saved(params)
        super().set_parameters(params, exact_match=exact_match, device=device)

    def _match_saved(self, params: dict[str, Any]) -> None:
        """A model saved before one of its options' defaults existed is rebuilt in the form it was saved
        in: with the actor on the critic's embedding and no ``actor_encoder`` in its policy_kwargs, with
        ``actor_encoder="shared"``; with no running scale for the critic and no ``critic_input`` in them
        (saved while the critic read z), with ``critic_input="embedding"``.

        :param params: the saved state dicts, by name"""
        saved = params.get("policy", {})
        own = "actor.features_extractor."
        match = {}
        if self.policy.actor_encoder == "tied" and any(
            k.startswith(own) and not k.startswith(own + "head.") for k in saved
        ):
            match["actor_encoder"] = "shared"
        if self.policy.critic_input == "running_rms" and saved and "critic_ms" not in saved:
            match["critic_input"] = "embedding"
        if match:
            self.policy_kwargs = {**self.policy_kwargs, **match}
            self._setup_model()

    def learn(  # noqa: PYI019 - typing.Self is Python 3.11+ (python_requires >=3.10)
        self: SelfMetricSAC,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMetricSAC:
        """SAC's ``learn``; tensorboard runs are named after the algorithm (``RAPSAC_1``, ...) by default."""
        name = type(self).__name__ if tb_log_name is None else tb_log_name
        return super().learn(total_timesteps, callback, log_interval, name, reset_num_timesteps, progress_bar)

    # ------------------------------------------------------------------ update
    @property
    def bf16_autocast(self) -> bool:
        """Whether the updates run under bf16 autocast on this model's device (``mixed_precision``)."""
        return uses_bf16(self.mixed_precision, self.device)

    def _autocast(self) -> contextlib.AbstractContextManager:
        if not self.bf16_autocast:
            return contextlib.nullcontext()
        return th.autocast(device_type=self.device.type, dtype=th.bfloat16)

    def _augment(self, observations: th.Tensor) -> th.Tensor:
        """Image augmentation of a batch (identity here; DrQ overrides)."""
        return observations

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.objective_optimizer is not None:
            optimizers.append(self.objective_optimizer)
        # alpha's optimiser keeps its own ent_coef_learning_rate (Table 2); SB3's SAC would reset it here
        self._update_learning_rate(optimizers)

        if self._n_updates == 0:
            # the released code's start (SAC-AE's loop): learning_starts updates at once on the random steps
            initial = self.learning_starts if self.initial_updates == -1 else self.initial_updates
            gradient_steps = max(gradient_steps, initial)
        logs: dict[str, list[th.Tensor]] = defaultdict(list)
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            self._gradient_step(data, logs)
            self._n_updates += 1

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for key, values in logs.items():
            self.logger.record(f"train/{key}", th.stack(values).mean().item())

    def entropy_coefficient(self) -> th.Tensor:
        """alpha, detached: exp(log alpha) where it is learned, else the fixed value."""
        return th.exp(self.log_ent_coef.detach()) if self.log_ent_coef is not None else self.ent_coef_tensor

    def _gradient_step(self, data: Any, logs: dict[str, list[th.Tensor]]) -> None:
        step = self._n_updates
        ent_coef = self.entropy_coefficient()
        with self._autocast():
            trunk, z, critic_loss, aux_loss = self._losses(data, ent_coef, logs)
        self._critic_and_objective_step(critic_loss, aux_loss)

        if step % self.actor_update_interval == 0:
            self._actor_and_alpha_step(trunk.detach(), z.detach(), ent_coef, logs)
        logs["ent_coef"].append(ent_coef.detach().reshape(()))

        if step % self.target_update_interval == 0:
            polyak_update(
                self._q_head_parameters(self.critic), self._q_head_parameters(self.critic_target), self.tau
            )
            polyak_update(
                self.policy.encoder.parameters(), self.policy.encoder_target.parameters(), self.encoder_tau
            )

    def _losses(
        self, data: Any, ent_coef: th.Tensor, logs: dict[str, list[th.Tensor]]
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor | None]:
        """The losses of one batch: one encoder pass with gradient (M augmented copies of s), target
        passes without (K copies of s', and s when the objective needs phi_bar(s)). The TD target's next
        action reads the target pass of s' (phi_bar's trunk through the actor's head, or phi_bar(s')).

        :return: the trunk's output and phi(s) of the first copy, the critic loss and the objective's
            loss (None without an objective)"""
        m, batch_size = self.n_augmentations, data.rewards.shape[0]
        discounts = data.discounts if getattr(data, "discounts", None) is not None else self.gamma
        needs_z_target = self.objective is not None and self.objective.needs_target_embedding
        trunk_all, z_all = self.policy.trunk_and_embed(self._augmented(data.observations))
        self.policy.observe_embedding(z_all)  # before any Q-value: one critic scale for the whole step
        with th.no_grad():
            next_obs = self._augmented(data.next_observations)
            # s' and s in a pass each: on a CPU one pass over both is slower than two, its activations
            # outgrow the cache (docs/benchmarks.md, issue 11)
            trunk_target, z_next_all = self.policy.trunk_and_embed(next_obs, target=True)
            z_target = (
                self.policy.trunk_and_embed(data.observations, target=True)[1] if needs_z_target else None
            )
            # TD target, averaged over the K next-observation augmentations (DrQ; K = 1 otherwise)
            next_features = self.policy.actor_features(trunk_target, z_next_all)
            next_actions, next_log_prob = self.actor.action_log_prob_from_features(next_features)
            next_q = (
                self.policy.min_q(self.critic_target, z_next_all, next_actions) - ent_coef * next_log_prob
            )
            target_q = data.rewards + (1 - data.dones) * discounts * next_q.view(m, -1, 1).mean(0)

        loss_fn = F.smooth_l1_loss if self.critic_loss == "huber" else F.mse_loss
        target_q = target_q.repeat(m, 1)
        q_values = self.policy.q_values(self.critic, z_all, data.actions.repeat(m, 1))
        critic_loss = sum(loss_fn(q, target_q) for q in q_values)
        assert isinstance(critic_loss, th.Tensor)  # one critic at least
        logs["critic_loss"].append(critic_loss.detach())
        # mean Q and TD target: the earliest sign of divergence
        logs["q_mean"].append(th.stack([q.detach().mean() for q in q_values]).mean())
        logs["target_q_mean"].append(target_q.detach().float().mean())
        z, trunk = z_all[:batch_size], trunk_all[:batch_size]
        if self.objective is None:
            return trunk, z, critic_loss, None
        batch = MetricBatch(
            z=self._objective_z(trunk, z),
            z_next=z_next_all[:batch_size],
            z_target=z_target,
            actions=data.actions,
            rewards=data.rewards,
            dones=data.dones,
            gamma=self.gamma,
        )
        aux_loss, aux_logs = self.objective(batch)
        for key, value in aux_logs.items():
            logs[key].append(value)
        return trunk, z, critic_loss, aux_loss

    def _objective_z(self, trunk: th.Tensor, z: th.Tensor) -> th.Tensor:
        """phi(s) for the auxiliary loss: z itself, or the same values with the parts of the encoder
        that it must not train (objective_trains_trunk, objective_trains_norm_affine) as constants."""
        if self.objective_trains_trunk and self.objective_trains_norm_affine:
            return z
        encoder = self.policy.encoder
        assert isinstance(encoder, TrunkEncoder)  # _setup_model checked
        trunk = trunk if self.objective_trains_trunk else trunk.detach()
        return (
            encoder.head(trunk)
            if self.objective_trains_norm_affine
            else encoder.head_fixed_norm_affine(trunk)
        )

    def _augmented(self, observations: th.Tensor) -> th.Tensor:
        if self.n_augmentations == 1:
            return self._augment(observations)
        return th.cat([self._augment(observations) for _ in range(self.n_augmentations)])

    def _critic_and_objective_step(self, critic_loss: th.Tensor, aux_loss: th.Tensor | None) -> None:
        """Step the critic and the objective on one forward pass.

        ``aux_update="separate"``: two optimiser steps (Algorithm 1 steps 3 and 6-8), both gradients
        taken at the current parameters before either optimiser moves them. ``"joint"``: one backward
        of the sum through the critic's optimiser (and the heads')."""
        separate = aux_loss is not None and self.aux_update == "separate"
        if separate:
            assert aux_loss is not None  # as separate says
            aux_params = self._objective_parameters()
            aux_grads = th.autograd.grad(aux_loss, aux_params, retain_graph=True, allow_unused=True)
        if self.objective_optimizer is not None:
            self.objective_optimizer.zero_grad(set_to_none=True)
        self.critic.optimizer.zero_grad(set_to_none=True)
        (critic_loss if aux_loss is None or separate else critic_loss + aux_loss).backward()
        if self.max_grad_norm is not None:
            th.nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
        self.critic.optimizer.step()
        if separate:
            for param, grad in zip(aux_params, aux_grads):
                param.grad = grad
        if self.objective_optimizer is not None:
            self.objective_optimizer.step()

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos) -> None:
        # rewards are checked here, on the host, as they arrive: no device sync per gradient step
        _check_finite_rewards(np.asarray(reward), self.num_timesteps)
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _actor_and_alpha_step(
        self, trunk: th.Tensor, z: th.Tensor, ent_coef: th.Tensor, logs: dict[str, list[th.Tensor]]
    ) -> None:
        """Actor (and alpha) on one batch's detached encoder pass: ``trunk`` and ``z`` = phi(s)."""
        with self._autocast():
            actions_pi, log_prob = self.actor.action_log_prob_from_features(
                self.policy.actor_features(trunk, z)
            )
            actor_loss = (ent_coef * log_prob - self.policy.min_q(self.critic, z, actions_pi)).mean()
        self.actor.optimizer.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor.optimizer.step()
        logs["actor_loss"].append(actor_loss.detach())

        if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
            assert isinstance(self.target_entropy, float)  # SB3's _setup_model resolved it
            ent_coef_loss = -(self.log_ent_coef * (log_prob.detach() + self.target_entropy)).mean()
            self.ent_coef_optimizer.zero_grad(set_to_none=True)
            ent_coef_loss.backward()
            self.ent_coef_optimizer.step()
            logs["ent_coef_loss"].append(ent_coef_loss.detach())

    @staticmethod
    def _q_head_parameters(critic: th.nn.Module) -> list[th.nn.Parameter]:
        return [p for name, p in critic.named_parameters() if not name.startswith("features_extractor.")]


def _check_action_space(algo: str, action_space: spaces.Space) -> None:
    if not isinstance(action_space, spaces.Box):
        raise ValueError(  # noqa: TRY004 - the documented, tested error for an unsupported space
            f"{algo} needs a continuous action space (gymnasium.spaces.Box), got {action_space}. "
            f"SAC-family algorithms cannot act in discrete spaces: use a continuous-action version of the "
            f"environment, or a discrete-action algorithm such as DQN or PPO."
        )


def _check_finite_rewards(rewards: np.ndarray, step: int) -> None:
    if not np.isfinite(rewards).all():
        raise ValueError(
            f"non-finite reward(s) {rewards[~np.isfinite(rewards)].tolist()} (NaN or inf) returned by the "
            f"environment at step {step}. Fix the environment's reward, or clip/replace it in a wrapper "
            f"(e.g. gymnasium.wrappers.TransformReward) before training."
        )
