"""DBCSAC: SAC with the DBC bisimulation loss (Zhang et al. 2021), a peer of RAP in the paper (Sec. 4.2)."""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3.common.type_aliases import GymEnv

from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.policies import MetricSACPolicy
from sb3_rap.objectives.dbc import DBCObjective
from sb3_rap.validation import DBCSAC_RULES, Rule, as_pair, check_call, keyword_defaults

DBC_DEFAULTS = keyword_defaults(DBCObjective)


class DBCSAC(MetricSAC):
    """SAC from pixels whose encoder is trained by the critic and DBC's losses: the bisimulation
    regression of embedding differences against ``|r_i - r_j| + gamma * W2`` of a learned Gaussian
    dynamics model (per dimension, as DBC's released code, by default), that model's NLL and a reward
    decoder. See :class:`MetricSAC` for the SAC part and
    :class:`DBCObjective` for the losses.

    The weights are DBC's released configuration: ``bisim_coef`` 0.5, dynamics and reward losses
    unweighted (1). DBC's ``decoder_weight_lambda`` (1e-7) is an L2 weight decay of the decoders'
    optimiser, not a loss weight, and is not applied here. The dynamics model is the framework's
    :class:`~sb3_rap.nn.heads.DynamicsHead` (RAP's; DBC's adds a LayerNorm after the hidden layer),
    fitted to the target encoder's phi_bar(s') (DBC: the online encoder's, detached).

    :param policy: "CnnPolicy", "MlpPolicy" or a policy class
    :param env: environment or its id
    :param bisim_coef: weight of the bisimulation loss (DBC: 0.5)
    :param dynamics_coef: weight of the dynamics-model NLL (DBC: 1)
    :param reward_coef: weight of the reward-decoder squared error (DBC: 1)
    :param dynamics_sigma_bounds: (min, max) of the dynamics-model std (DBC: (1e-4, 10))
    :param head_hidden: width of the dynamics model and reward decoder (DBC: 512)
    :param per_dimension: regress each embedding dimension on its own, as DBC's released code
        (default); False is the paper's Eq. 4 with full-vector norms (see :class:`DBCObjective`)
    :param kwargs: everything :class:`MetricSAC` takes
    """

    argument_rules: ClassVar[dict[str, Rule]] = DBCSAC_RULES

    def __init__(
        self,
        policy: str | type[MetricSACPolicy],
        env: GymEnv | str,
        bisim_coef: float = DBC_DEFAULTS["bisim_coef"],
        dynamics_coef: float = DBC_DEFAULTS["dynamics_coef"],
        reward_coef: float = DBC_DEFAULTS["reward_coef"],
        dynamics_sigma_bounds: tuple[float, float] = DBC_DEFAULTS["dynamics_sigma_bounds"],
        head_hidden: int = DBC_DEFAULTS["hidden"],
        per_dimension: bool = DBC_DEFAULTS["per_dimension"],
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        check_call(DBCSAC, self, locals())
        super().__init__(policy, env, _init_setup_model=False, **kwargs)
        self.bisim_coef = bisim_coef
        self.dynamics_coef = dynamics_coef
        self.reward_coef = reward_coef
        self.dynamics_sigma_bounds = as_pair(dynamics_sigma_bounds)
        self.head_hidden = head_hidden
        self.per_dimension = per_dimension
        if _init_setup_model:
            self._setup_model()

    def _make_objective(self) -> DBCObjective:
        return DBCObjective(
            self.features_dim,
            self.action_dim,
            bisim_coef=self.bisim_coef,
            dynamics_coef=self.dynamics_coef,
            reward_coef=self.reward_coef,
            hidden=self.head_hidden,
            dynamics_sigma_bounds=self.dynamics_sigma_bounds,
            per_dimension=self.per_dimension,
        )
