"""RAPSAC: SAC with the RAP behavioural-metric loss (Chen & Pan, NeurIPS 2022)."""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3.common.type_aliases import GymEnv

from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.policies import MetricSACPolicy
from sb3_rap.objectives.rap import RAPObjective
from sb3_rap.validation import RAPSAC_RULES, OneOf, Rule, as_pair, check_call, keyword_defaults

# What the presets change (RAP_SPEC.md sections 1 and 3, docs/learning.md); everything else is Table 2.
# "paper": Eq. 15 as printed, the dynamics model reading the online phi(s) that is being trained.
# "default": the same equations with the next-state term computed from the target encoder's phi_bar(s),
# a target as the text after Eq. 15 names it, and an angle weight k = 10 of the order of the embedding's
# norms, so that Def. 5.4 can rank pairs by direction, and a dynamics head that predicts the embedding's
# change, so that its first predictions are not the origin; Eq. 15's x |x| fitted to its target with a
# Gauss-Newton scale (Eq. 15's minimiser over reward noise, a gradient linear in x: the square's quartic
# scale switched Algorithm 1's RAP step off under Adam and then ran away, and the target's root leaned the
# metric towards shift-MICo), in one backward with the TD loss at weight 0.1, where the separate step's
# Adam would give RAP the critic's step size whatever its weight; the literal form broke learning
# (docs/learning.md, sections 1i and 1k).
# "official": the authors' released code.
RAP_DEFAULTS = keyword_defaults(RAPObjective)
SAC_DEFAULTS = keyword_defaults(MetricSAC)
POLICY_DEFAULTS = keyword_defaults(MetricSACPolicy)
_DEFAULT_PRESET: dict[str, Any] = dict(  # RAPObjective's and MetricSAC's defaults, where not named
    rap_coef=0.1,
    angle_weight=RAP_DEFAULTS["angle_weight"],
    next_state_distance=RAP_DEFAULTS["next_state_distance"],
    rap_huber=RAP_DEFAULTS["huber"],
    rap_form="scaled_square",
    reward_coef=RAP_DEFAULTS["reward_coef"],
    reward_sigma_bounds=RAP_DEFAULTS["reward_sigma_bounds"],
    critic_loss=SAC_DEFAULTS["critic_loss"],
    max_grad_norm=SAC_DEFAULTS["max_grad_norm"],
    aux_update="joint",
    next_state_encoder=RAP_DEFAULTS["next_state_encoder"],
    residual_dynamics=RAP_DEFAULTS["residual_dynamics"],
    metric_units="fitted",
    heads_train_encoder=False,
    critic_input=POLICY_DEFAULTS["critic_input"],  # the presets below feed z itself, as the paper and code do
)
PRESETS: dict[str, dict[str, Any]] = {
    "default": _DEFAULT_PRESET,
    "paper": {
        **_DEFAULT_PRESET,
        "angle_weight": 1e-5,
        "rap_form": "square",
        "rap_coef": RAP_DEFAULTS["rap_coef"],
        "aux_update": SAC_DEFAULTS["aux_update"],
        "next_state_encoder": "online",
        "residual_dynamics": False,
        "metric_units": "fixed",
        "critic_input": "embedding",
    },
    "official": {
        **_DEFAULT_PRESET,
        "angle_weight": 1e-6,
        "next_state_distance": "w2",
        "rap_huber": True,
        "rap_form": "square",
        "rap_coef": RAP_DEFAULTS["rap_coef"],
        "aux_update": SAC_DEFAULTS["aux_update"],
        "reward_coef": 0.5,
        "reward_sigma_bounds": (1e-4, 1.0),
        "critic_loss": "huber",
        "max_grad_norm": 40.0,
        "next_state_encoder": "online",
        "residual_dynamics": False,
        "metric_units": "fixed",
        "heads_train_encoder": True,
        "critic_input": "embedding",
    },
}


class RAPSAC(MetricSAC):
    """SAC from pixels whose encoder is trained by the critic and the RAP loss (Eq. 15 / 23),
    with learned Gaussian reward and dynamics heads. See :class:`MetricSAC` for the SAC part
    and the update order.

    ``preset="default"`` is the paper's loss with its next-state term computed as a target: the
    dynamics model predicts from the target encoder's phi_bar(s) (the text after Eq. 15 names
    phi_bar as the stop-gradient copy), and the angle weight of Def. 5.4 is k = 10 instead of 1e-5:
    with the paper's k the distance reads only norms, cannot rank pairs (docs/learning.md, section 5)
    and turns a LayerNorm embedding towards one direction on pixels (section 1b). Its dynamics head
    predicts the change of the embedding (``residual_dynamics``): an untrained plain head predicts
    next states near the origin, and the first RAP targets then pull every pair together (section 1g).
    It fits Eq. 15's ``x |x|``, with ``x = d - gamma d'``, to the reward-corrected target with a
    Gauss-Newton scale (``rap_form="scaled_square"``: Eq. 15's minimiser over reward noise, a gradient
    linear in ``x``) in one backward with the TD loss, RAP at weight 0.1 (``aux_update="joint"``,
    ``rap_coef=0.1``): Eq. 15's square is quartic in the distances, and under Algorithm 1's separate
    Adam step it diverged at the start, which left the RAP step about 1e-3 of the critic's for
    thousands of updates, and then ran away once Adam forgot (section 1i); fitting ``x`` to the
    target's root instead (``"root"``) leans the metric towards shift-MICo (sections 1k, 5).
    ``angle_weight="auto"`` sets ``k = rms(r) / ((1 - gamma) pi / 2)`` from the running root mean
    square of the rewards (section 1f: it met the state targets and collapsed on the pixel
    Pendulum, whose rewards carry a large constant offset). A terminated
    transition leads to the absorbing state (``absorbing_terminals``, section 1c). The reward and
    dynamics heads are trained by their NLLs alone, as Algorithm 1's steps 6-7 write it
    (``heads_train_encoder=False``): through the encoder they cost RAPSAC its lead under a distractor
    (section 1p). The Q-networks read z over one running rms of the training batches (the policy's
    ``critic_input="running_rms"``, every ``MetricSAC``'s default): the RAP term grows the embedding's norms,
    and read as they are they enlarged the critic's steps (sections 1ae, 1au-1aw).
    ``preset="paper"`` is Eq. 15 as printed (k = 1e-5, the square, Algorithm 1's separate step,
    alpha_RAP = 0.5, the heads trained by their NLLs alone, the critic reading z itself), the prediction
    from the online phi(s) that the same loss trains; on Pendulum it learned, peaked and then collapsed
    (docs/learning.md).
    ``preset="official"`` follows the authors' released code: angle weight 1e-6, per-dimension W2
    next-state term, Huber RAP and critic losses, reward std capped at 1, reward NLL weight 0.5,
    critic gradient clipping at 40, the separate step with alpha_RAP = 0.5, the critic reading z itself. An
    argument left at None takes its preset value; an explicit one (``critic_input`` in ``policy_kwargs``
    included) overrides it.

    :param policy: "CnnPolicy", "MlpPolicy" or a policy class
    :param env: environment or its id
    :param preset: "default", "paper" or "official"
    :param rap_coef: alpha_RAP, weight of the RAP loss (preset: 0.1 in "default", Table 2's 0.5 in
        "paper" and "official")
    :param dynamics_coef: alpha_P, weight of the dynamics-head NLL (Table 2: 1e-4)
    :param reward_coef: weight of the reward-head NLL (preset)
    :param angle_weight: k of the embedding distance, Def. 5.4, a number or "auto" (preset)
    :param reward_correction: subtract the reward variances of Eq. 11; False is the App. D.1 ablation
        "RAP w/o reward correction"
    :param learned_dynamics: next states from the dynamics head's means; False is the App. D.1 ablation
        "RAP w/o learned dynamics" (target encoder on the sampled next observation)
    :param next_state_distance: "rap" (RAP distance of predicted means) or "w2" (preset)
    :param rap_huber: smooth-L1 RAP loss instead of squared (preset)
    :param rap_form: what the RAP loss fits, with ``x = d - gamma d'``: "square" (Eq. 15, ``x^2`` to the
        reward-corrected target), "signed_square" (``x |x|``), "root" (``x`` to the target's square root,
        the operator's root of Eq. 15 with a gradient linear in ``x``), "scaled_square" (``x |x|`` with a
        Gauss-Newton scale: Eq. 15's minimiser over reward noise where the mean target is >= 0, and a
        gradient linear in ``x``) (preset) or "operator_square" (the same, with the target of a pair at
        ``x < 0`` floored at 0: no pull below ``d = gamma d'`` where the variances exceed the reward
        gaps); docs/learning.md 1h, 1i, 1w, 5
    :param reward_sigma_bounds: (min, max) of the reward-head std (preset)
    :param dynamics_sigma_bounds: (min, max) of the dynamics-head std
    :param residual_dynamics: the dynamics head predicts the change of the embedding,
        ``mu_P = z + MLP(z, a)`` (ours; preset "default"); False ("paper", "official") is the plain MLP
        of the paper and the released code, whose untrained predictions near the origin make the first
        RAP targets pull every pair together (docs/learning.md, section 1g)
    :param next_state_encoder: the encoder that embeds s for the dynamics model's next-state
        prediction in the RAP target: "target" phi_bar(s) (preset "default") or "online" phi(s)
        ("paper", "official")
    :param absorbing_terminals: a terminated transition's next state in the RAP target is the
        absorbing state, embedded at the origin (ours; the paper's tasks never terminate, so it changes
        nothing there); False ignores terminations
    :param reward_scale: "std" measures the RAP target's rewards in units of their running std
        (ours, a probe: docs/learning.md section 4); "none" as the paper
    :param metric_units: the units of Def. 5.4's norm and angle parts (preset): "fitted" (both fitted to
        Eq. 15's targets, the default), "scaled" (one fitted unit, k's ratio kept) or "fixed" (the paper's)
    :param heads_train_encoder: the reward and dynamics NLLs also train the encoder (the released code,
        preset "official"); False keeps them to the heads (Algorithm 1's steps 6-7: presets "default" and
        "paper", docs/learning.md section 1p)
    :param metric_projection: measure Def. 5.4 on a linear map ``W phi(s)`` trained by the RAP loss, not
        on the critic's embedding itself (ours, an option: docs/learning.md 1v)
    :param head_hidden: width of the two-layer reward and dynamics MLPs (App. B.3: 512)
    :param critic_loss: "mse" or "huber" (preset)
    :param max_grad_norm: critic/encoder gradient clipping (preset; ``float("inf")`` disables it)
    :param aux_update: "separate" (Algorithm 1's own encoder step) or "joint" (one backward of the
        critic's and the objective's losses, ``rap_coef`` then weighing RAP against TD) (preset)
    :param kwargs: everything :class:`MetricSAC` takes
    """

    argument_rules: ClassVar[dict[str, Rule]] = {**RAPSAC_RULES, "preset": OneOf(tuple(PRESETS))}

    def __init__(
        self,
        policy: str | type[MetricSACPolicy],
        env: GymEnv | str,
        preset: str = "default",
        rap_coef: float | None = None,
        dynamics_coef: float = RAP_DEFAULTS["dynamics_coef"],
        reward_coef: float | None = None,
        angle_weight: float | str | None = None,
        reward_correction: bool = RAP_DEFAULTS["reward_correction"],
        learned_dynamics: bool = RAP_DEFAULTS["learned_dynamics"],
        next_state_distance: str | None = None,
        rap_huber: bool | None = None,
        rap_form: str | None = None,
        reward_sigma_bounds: tuple[float, float] | None = None,
        dynamics_sigma_bounds: tuple[float, float] = RAP_DEFAULTS["dynamics_sigma_bounds"],
        residual_dynamics: bool | None = None,
        next_state_encoder: str | None = None,
        absorbing_terminals: bool = RAP_DEFAULTS["absorbing_terminals"],
        reward_scale: str = RAP_DEFAULTS["reward_scale"],
        metric_units: str | None = None,
        heads_train_encoder: bool | None = None,
        metric_projection: bool = RAP_DEFAULTS["metric_projection"],
        head_hidden: int = RAP_DEFAULTS["hidden"],
        critic_loss: str | None = None,
        max_grad_norm: float | None = None,
        aux_update: str | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        check_call(RAPSAC, self, locals())
        given: dict[str, Any] = dict(
            rap_coef=rap_coef,
            angle_weight=angle_weight,
            next_state_distance=next_state_distance,
            rap_huber=rap_huber,
            rap_form=rap_form,
            reward_coef=reward_coef,
            reward_sigma_bounds=reward_sigma_bounds,
            critic_loss=critic_loss,
            max_grad_norm=max_grad_norm,
            aux_update=aux_update,
            residual_dynamics=residual_dynamics,
            next_state_encoder=next_state_encoder,
            metric_units=metric_units,
            heads_train_encoder=heads_train_encoder,
        )
        resolved = {k: PRESETS[preset][k] if v is None else v for k, v in given.items()}
        # the preset's critic input, unless policy_kwargs name one
        policy_kwargs = {
            "critic_input": PRESETS[preset]["critic_input"],
            **(kwargs.pop("policy_kwargs", None) or {}),
        }
        super().__init__(
            policy,
            env,
            critic_loss=resolved.pop("critic_loss"),
            max_grad_norm=resolved.pop("max_grad_norm"),
            aux_update=resolved.pop("aux_update"),
            policy_kwargs=policy_kwargs,
            _init_setup_model=False,
            **kwargs,
        )
        self.preset = preset
        self.rap_coef = resolved["rap_coef"]
        self.dynamics_coef = dynamics_coef
        self.reward_correction = reward_correction
        self.learned_dynamics = learned_dynamics
        self.dynamics_sigma_bounds = as_pair(dynamics_sigma_bounds)
        self.residual_dynamics = resolved["residual_dynamics"]
        self.next_state_encoder = resolved["next_state_encoder"]
        self.absorbing_terminals = absorbing_terminals
        self.reward_scale = reward_scale
        self.metric_units = resolved["metric_units"]
        self.heads_train_encoder = resolved["heads_train_encoder"]
        self.metric_projection = metric_projection
        self.head_hidden = head_hidden
        self.angle_weight = resolved["angle_weight"]
        self.next_state_distance = resolved["next_state_distance"]
        self.rap_huber = resolved["rap_huber"]
        self.rap_form = resolved["rap_form"]
        self.reward_coef = resolved["reward_coef"]
        self.reward_sigma_bounds = tuple(resolved["reward_sigma_bounds"])
        if _init_setup_model:
            self._setup_model()

    def _match_saved(self, params: dict[str, Any]) -> None:
        """MetricSAC's; a model saved before fitted units existed (no ``units`` in its saved objective)
        is rebuilt with ``metric_units="fixed"``, the units it was trained in."""
        super()._match_saved(params)
        saved = params.get("objective", {})
        if self.metric_units != "fixed" and not any(k.startswith("units.") for k in saved):
            self.metric_units = "fixed"
            self._setup_model()

    def _make_objective(self) -> RAPObjective:
        return RAPObjective(
            self.features_dim,
            self.action_dim,
            rap_coef=self.rap_coef,
            dynamics_coef=self.dynamics_coef,
            reward_coef=self.reward_coef,
            angle_weight=self.angle_weight,
            reward_correction=self.reward_correction,
            learned_dynamics=self.learned_dynamics,
            next_state_distance=self.next_state_distance,
            huber=self.rap_huber,
            form=self.rap_form,
            hidden=self.head_hidden,
            reward_sigma_bounds=self.reward_sigma_bounds,
            dynamics_sigma_bounds=self.dynamics_sigma_bounds,
            residual_dynamics=self.residual_dynamics,
            next_state_encoder=self.next_state_encoder,
            absorbing_terminals=self.absorbing_terminals,
            reward_scale=self.reward_scale,
            metric_units=self.metric_units,
            heads_train_encoder=self.heads_train_encoder,
            metric_projection=self.metric_projection,
        )
