"""The RAP objective (paper Sec. 5.2, Eq. 15 / 23) with its Gaussian reward and dynamics heads."""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from sb3_rap.nn.distances import per_dim_gaussian_w2, rap_distance_parts
from sb3_rap.nn.heads import HIDDEN, SIGMA_BOUNDS, DynamicsHead, RewardHead
from sb3_rap.nn.losses import RAP_FORMS, gaussian_nll, rap_loss, rap_target, signed_root
from sb3_rap.nn.metric_units import MetricUnits
from sb3_rap.nn.running_mean import update_running_mean
from sb3_rap.objectives.base import AuxiliaryObjective, DiagnosticBatch, MetricBatch, random_pairs

NEXT_STATE_DISTANCES = ("rap", "w2")
NEXT_STATE_ENCODERS = ("online", "target")
REWARD_SCALES = ("none", "std")
METRIC_UNITS = ("fixed", "fitted", "scaled")


class RAPObjective(AuxiliaryObjective):
    """``rap_coef * L_RAP + dynamics_coef * L_P + reward_coef * L_r`` on one batch.

    - L_r: Gaussian NLL of the buffer reward under r_psi(phi(s)) (App. B.1.2).
    - L_P: Gaussian NLL of the stop-gradient next embedding phi_bar(s') under P_eta(phi(s), a).
    - The next-state term is a target without gradient: the dynamics head's prediction from the
      target encoder's phi_bar(s) (``next_state_encoder="target"``) or from phi(s) ("online", Eq. 15
      as printed).
    - L_RAP: Eq. 15 over pairs (i, perm(i)). Next states are the dynamics head's predicted means
      (``next_state_distance="rap"``: the RAP distance of the means, as the paper;
      ``"w2"``: the released code's per-dimension W2 of the predicted Gaussians), or, with
      ``learned_dynamics=False`` (App. D.1 ablation), the target embeddings of the sampled next
      observations.

    :param features_dim: embedding size n
    :param action_dim: action size |A|
    :param rap_coef: alpha_RAP
    :param dynamics_coef: alpha_P
    :param reward_coef: weight of the reward-head NLL
    :param angle_weight: k of Def. 5.4, or "auto": k in the metric's units,
        ``k = rms(r) / ((1 - gamma) * pi / 2)`` with rms(r) the running root mean square of the batch
        rewards (see ``_auto_angle_weight``)
    :param reward_correction: subtract the reward variances (Eq. 11); False is the ablation
    :param learned_dynamics: next states from the dynamics head; False is the ablation
    :param next_state_distance: "rap" or "w2", see above
    :param huber: smooth-L1 instead of the squared RAP loss
    :param form: what is fitted, ``x = d - gamma d'``: "square" (Eq. 15's ``x^2`` to the target),
        "signed_square" (``x |x|``), "root" (``x`` to the target's root) or "scaled_square"; see ``rap_loss``
    :param hidden: width of the heads
    :param reward_sigma_bounds: (min, max) of the reward std
    :param dynamics_sigma_bounds: (min, max) of the dynamics std
    :param residual_dynamics: the dynamics mean is ``z + MLP(z, a)`` (see ``RAPSAC``)
    :param next_state_encoder: which encoder embeds s before the dynamics model predicts the next
        state of the RAP target: "target" phi_bar(s) (needs ``batch.z_target``) or "online" phi(s)
    :param absorbing_terminals: a terminated transition's next state is the absorbing state (see
        ``_next_state_distance``); False ignores terminations, as the paper's never-ending tasks allow
    :param reward_scale: "std" measures the rewards of the RAP target in units of their running std
        (a constant factor on the whole metric, so its ranking and Thm 5.3's bound keep their form);
        "none" uses them as they are
    :param metric_units: "fixed": Def. 5.4 with unit norms and ``k = angle_weight``; "fitted": the norm
        and angle parts in units fitted to the targets (:class:`MetricUnits`, ``angle_weight`` the angle
        unit before the first batch); "scaled": Def. 5.4 with ``k = angle_weight`` in one fitted unit;
        both need ``next_state_distance="rap"``
    :param heads_train_encoder: the reward and dynamics NLLs reach the encoder through z (the released
        code, with its weights); False keeps them to the heads, as Algorithm 1's steps 6-7 (the paper),
        so that only L_Q and L_RAP train the encoder
    :param metric_projection: measure Def. 5.4 on ``W z``, a bias-free linear map trained by L_RAP, instead
        of on the critic's embedding z (ours, docs/learning.md 1v): the metric's few dimensions can then
        sit in ``W`` rather than in z; both sides of Eq. 15 (and the absorbing state at the origin) go
        through the same ``W``; needs ``next_state_distance="rap"``
    """

    learns_distance = True
    reward_var: Tensor  # the buffer of reward_scale="std"
    reward_ms: Tensor  # the buffers of angle_weight="auto"
    auto_gamma: Tensor

    def __init__(
        self,
        features_dim: int,
        action_dim: int,
        rap_coef: float = 0.5,
        dynamics_coef: float = 1e-4,
        reward_coef: float = 1.0,
        angle_weight: float | str = 10.0,
        reward_correction: bool = True,
        learned_dynamics: bool = True,
        next_state_distance: str = "rap",
        huber: bool = False,
        form: str = "square",
        hidden: int = HIDDEN,
        reward_sigma_bounds: tuple[float, float] = SIGMA_BOUNDS,
        dynamics_sigma_bounds: tuple[float, float] = SIGMA_BOUNDS,
        residual_dynamics: bool = True,
        next_state_encoder: str = "target",
        absorbing_terminals: bool = True,
        reward_scale: str = "none",
        metric_units: str = "fixed",
        heads_train_encoder: bool = True,
        metric_projection: bool = False,
    ) -> None:
        super().__init__()
        if reward_scale not in REWARD_SCALES:
            raise ValueError(f"reward_scale must be one of {REWARD_SCALES}, got {reward_scale!r}")
        self.reward_scale = reward_scale
        if reward_scale == "std":  # running variance of the batch rewards (negative: none seen yet), saved
            self.register_buffer("reward_var", torch.tensor(-1.0))
        if next_state_distance not in NEXT_STATE_DISTANCES:
            raise ValueError(
                f"next_state_distance must be one of {NEXT_STATE_DISTANCES}, got {next_state_distance!r}"
            )
        if angle_weight == "auto":  # running mean of r^2 and the gamma it was seen with (-1: none yet), saved
            self.register_buffer("reward_ms", torch.tensor(-1.0))
            self.register_buffer("auto_gamma", torch.tensor(-1.0))
        elif isinstance(angle_weight, str):
            raise ValueError(f"angle_weight must be a number >= 0 or 'auto', got {angle_weight!r}")
        self.rap_coef = rap_coef
        self.dynamics_coef = dynamics_coef
        self.reward_coef = reward_coef
        self.angle_weight = angle_weight
        self.reward_correction = reward_correction
        self.learned_dynamics = learned_dynamics
        self.next_state_distance = next_state_distance
        self.huber = huber
        if form not in RAP_FORMS:
            raise ValueError(f"form must be one of {RAP_FORMS}, got {form!r}")
        self.form = form
        if next_state_encoder not in NEXT_STATE_ENCODERS:
            raise ValueError(
                f"next_state_encoder must be one of {NEXT_STATE_ENCODERS}, got {next_state_encoder!r}"
            )
        self.next_state_encoder = next_state_encoder
        self.absorbing_terminals = absorbing_terminals
        self.heads_train_encoder = heads_train_encoder
        # phi_bar(s) feeds the dynamics model's prediction only when the next states are learned
        self.needs_target_embedding = learned_dynamics and next_state_encoder == "target"
        if metric_units not in METRIC_UNITS:
            raise ValueError(f"metric_units must be one of {METRIC_UNITS}, got {metric_units!r}")
        if metric_units != "fixed" and (next_state_distance != "rap" or angle_weight == "auto"):
            raise ValueError(
                f"metric_units={metric_units!r} fits the units of Def. 5.4's norm and angle parts: it needs "
                f"next_state_distance='rap' (got {next_state_distance!r}) and a number for angle_weight, the "
                f"angle unit before the first fit (got {angle_weight!r})"
            )
        if metric_projection and next_state_distance != "rap":
            raise ValueError(
                f"metric_projection=True maps embeddings, not Gaussians: it needs next_state_distance='rap' "
                f"(got {next_state_distance!r})"
            )
        # orthogonal at the start (the objective's init): Def. 5.4's distances as without it
        self.projection = nn.Linear(features_dim, features_dim, bias=False) if metric_projection else None
        self.units = (
            None
            if metric_units == "fixed"
            else MetricUnits(float(angle_weight), fixed_ratio=metric_units == "scaled")
        )
        self.reward_head = RewardHead(features_dim, hidden, reward_sigma_bounds)
        self.dynamics_head = DynamicsHead(
            features_dim, action_dim, hidden, dynamics_sigma_bounds, residual_dynamics
        )

    def distance(self, x: Tensor, y: Tensor) -> Tensor:
        """Def. 5.4, ``||x||^2 + ||y||^2 + k theta(x, y)``, each part in its current unit (of ``W x`` and
        ``W y`` with ``metric_projection``)."""
        return self._combine(*rap_distance_parts(self._metric_space(x), self._metric_space(y)))

    def _metric_space(self, z: Tensor) -> Tensor:
        """Where Def. 5.4 is measured: z, or ``W z`` with ``metric_projection``."""
        return z if self.projection is None else self.projection(z)

    def _combine(self, norm_part: Tensor, angle_part: Tensor) -> Tensor:
        norm_unit = 1.0 if self.units is None else self.units.units()[0]
        return norm_unit * norm_part + self.current_angle_weight() * angle_part

    def current_angle_weight(self) -> float | Tensor:
        """k of Def. 5.4: the number given, or with "auto" a tensor set by the training batches so far
        (read without a host synchronisation while training); with fitted units, the fitted angle unit."""
        if self.units is not None:
            return self.units.units()[1]
        if self.angle_weight != "auto":
            return float(self.angle_weight)
        if not self.training and float(self.reward_ms) < 0:
            raise RuntimeError(
                "angle_weight='auto' is set from the training batches' rewards, and none has been seen yet: "
                "train before measuring distances, or give angle_weight a number."
            )
        return self.reward_ms.clamp_min(1e-12).sqrt() / ((1.0 - self.auto_gamma) * math.pi / 2)

    def _auto_angle_weight(self, rewards: Tensor, gamma: float) -> None:
        """Update the running mean of r^2 behind angle_weight="auto" (training mode only).

        Why this k: with LayerNorm embeddings every ``||z||^2`` is about n, so the only part of Def. 5.4
        that differs between pairs is ``k * theta``, in [0, k pi]; Eq. 15's fixed point puts distances
        at the scale of the rewards over (1 - gamma). This k puts a typical pair at theta ~ pi / 2.
        The root mean square, not the std: with terminations the absorbing state's reward is 0, so
        the rewards' size relative to 0 is part of the metric (docs/learning.md section 1f).
        """
        if self.training:
            update_running_mean(self.reward_ms, rewards.float().pow(2).mean())
            self.auto_gamma.fill_(gamma)

    def diagnostics(self, batch: DiagnosticBatch) -> dict[str, float]:
        """The learned distance's (see the base class), the reward head's mean sigma and the dynamics
        head's squared error against phi_bar(s')."""
        mu_next = self.dynamics_head(batch.z, batch.actions)[0]
        return {
            **super().diagnostics(batch),
            "reward_sigma_mean": float(self.reward_head(batch.z)[1].mean()),
            "dynamics_mse": float((mu_next - batch.z_next).pow(2).mean()),
        }

    def _next_state_distance(
        self,
        batch: MetricBatch,
        j: Tensor,
        mu_p: Tensor,
        sigma_p: Tensor,
        fit_to: tuple[Tensor, Tensor, Tensor] | None = None,
    ) -> Tensor:
        """The next-state term of Eq. 15 for the pairs (i, j); a target, without gradient.

        ``fit_to = (norm part, angle part, Eq. 15 target)`` of the pairs' own distances first fits the
        metric's units to them (``metric_units`` "fitted" or "scaled"), so that both sides of Eq. 15 are
        measured in the new units.

        A terminated transition (``dones``, time limits excluded) leads to the absorbing state, which
        is embedded at the origin: its distance to a next state x is ``||x||^2`` (the angle to 0 is
        undefined), 0 between two absorbing states; as a Gaussian (W2) it is the point mass at 0.
        The paper's tasks never terminate, so there this changes nothing.
        """
        x, sigma, alive = self._next_states(batch, mu_p, sigma_p)
        if self.learned_dynamics and self.next_state_distance == "w2":
            return per_dim_gaussian_w2(x, sigma, x[j], sigma[j])
        with torch.no_grad():  # W of the origin is the origin: the absorbing state stays there
            x = self._metric_space(x)
        norm_next, angle_next = self._next_state_parts(x, alive, j)
        if fit_to is not None and self.units is not None:
            norm_part, angle_part, target = fit_to
            self.units.update(
                norm_part - batch.gamma * norm_next,
                angle_part - batch.gamma * angle_next,
                signed_root(target),
            )
        return self._combine(norm_next, angle_next)

    def _next_states(
        self, batch: MetricBatch, mu_p: Tensor, sigma_p: Tensor
    ) -> tuple[Tensor, Tensor, Tensor]:
        """The next states of the RAP target, detached: ``(mean, std, alive)``, a terminated transition's
        at the origin (see ``_next_state_distance``)."""
        alive = 1.0 - batch.dones.float()
        if not self.absorbing_terminals:
            alive = torch.ones_like(alive)
        if not self.learned_dynamics:  # App. D.1 ablation: the sampled next observations
            return batch.z_next.float() * alive, torch.zeros_like(batch.z_next.float()), alive
        if self.next_state_encoder == "target":  # the dynamics model's prediction from phi_bar(s)
            with torch.no_grad():
                mu_p, sigma_p = self.dynamics_head(batch.z_target, batch.actions)
        return (mu_p * alive).detach(), (sigma_p * alive).detach(), alive

    @staticmethod
    def _next_state_parts(x: Tensor, alive: Tensor, j: Tensor) -> tuple[Tensor, Tensor]:
        """Def. 5.4's norm and angle parts between the next states of the pairs (i, j); no angle where
        one of them is the absorbing state."""
        norm_next, angle_next = rap_distance_parts(x, x[j])
        both_alive = (alive * alive[j]).squeeze(-1) > 0
        return norm_next, torch.where(both_alive, angle_next, torch.zeros_like(angle_next))

    def _reward_std(self, rewards: Tensor) -> Tensor:
        """Running std of the batch rewards (exponential average of the variance; the first batch's
        variance to start), updated in training mode only; the std is floored at 1e-4 for constant rewards."""
        if self.training:
            update_running_mean(self.reward_var, rewards.float().var())
        return self.reward_var.clamp_min(1e-8).sqrt()

    def forward(self, batch: MetricBatch) -> tuple[Tensor, dict[str, Tensor]]:
        z = batch.z
        z_heads = z if self.heads_train_encoder else z.detach()  # Algorithm 1 steps 6-7: the heads only
        mu_r, sigma_r = self.reward_head(z_heads)
        mu_p, sigma_p = self.dynamics_head(z_heads, batch.actions)
        reward_loss = gaussian_nll(batch.rewards, mu_r, sigma_r)
        dynamics_loss = gaussian_nll(batch.z_next, mu_p, sigma_p)

        r, s = batch.rewards.squeeze(-1), sigma_r.squeeze(-1)
        if self.reward_scale == "std":
            scale = self._reward_std(batch.rewards)
            r, s = r / scale, s / scale
        if self.angle_weight == "auto":  # in the units of the rewards the target sees
            self._auto_angle_weight(r, batch.gamma)
        j = random_pairs(z.shape[0], z.device)
        z_metric = self._metric_space(z)
        norm_part, angle_part = rap_distance_parts(z_metric, z_metric[j])
        fit_to = None
        if self.units is not None and self.training:  # fit the units, then measure both sides in them
            target = rap_target(r, r[j], s, s[j], self.reward_correction)
            fit_to = (norm_part.detach(), angle_part.detach(), target)
        d_next = self._next_state_distance(batch, j, mu_p, sigma_p, fit_to)
        d = self._combine(norm_part, angle_part)
        loss_rap = rap_loss(
            d, d_next, r, r[j], s, s[j], batch.gamma, self.reward_correction, self.huber, self.form
        )

        total = self.rap_coef * loss_rap + self.dynamics_coef * dynamics_loss + self.reward_coef * reward_loss
        logs = {
            "rap_loss": loss_rap.detach(),
            "reward_loss": reward_loss.detach(),
            "dynamics_loss": dynamics_loss.detach(),
            "reward_sigma": sigma_r.detach().mean(),
            "embedding_distance": d.detach().mean(),
        }
        if self.units is not None:
            units = self.units.units().clone()  # not a view of the buffer, which the next batch moves
            logs["norm_unit"], logs["angle_unit"] = units.unbind()
        return total, logs
