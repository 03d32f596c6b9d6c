"""MICoSAC: SAC with the MICo loss (Castro et al. 2021), a peer of RAP in the paper (Sec. 4.1, Eq. 7)."""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3.common.type_aliases import GymEnv

from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.policies import MetricSACPolicy
from sb3_rap.objectives.mico import MICoObjective
from sb3_rap.validation import MICOSAC_RULES, Rule, check_call, keyword_defaults

MICO_DEFAULTS = keyword_defaults(MICoObjective)


class MICoSAC(MetricSAC):
    """SAC from pixels whose encoder is trained by the critic and the MICo loss: the sampled
    "shift MICo" regression of Eq. 7 over all pairs of the batch, online distance against the
    target encoder. See :class:`MetricSAC` for the SAC part and :class:`MICoObjective` for the loss.

    MICo's agents put ``(1 - w) * L_TD + w * L_MICo`` through one optimiser: that is
    ``aux_update="joint"``. With the default ``aux_update="separate"`` (RAP's Algorithm 1) the
    auxiliary loss gets an Adam step of its own, and Adam ignores a constant factor on its loss
    (up to its eps): as MICo's loss is the objective's only one, ``mico_weight`` then changes
    little (0 switches the loss off).

    :param policy: "CnnPolicy", "MlpPolicy" or a policy class
    :param env: environment or its id
    :param mico_weight: weight of the MICo loss (0.5, as MICo's IQN and QR-DQN agents' w)
    :param beta: weight of the angle in MICo's distance U (MICo: 0.1)
    :param kwargs: everything :class:`MetricSAC` takes
    """

    argument_rules: ClassVar[dict[str, Rule]] = MICOSAC_RULES

    def __init__(
        self,
        policy: str | type[MetricSACPolicy],
        env: GymEnv | str,
        mico_weight: float = MICO_DEFAULTS["mico_weight"],
        beta: float = MICO_DEFAULTS["beta"],
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        check_call(MICoSAC, self, locals())
        super().__init__(policy, env, _init_setup_model=False, **kwargs)
        self.mico_weight = mico_weight
        self.beta = beta
        if _init_setup_model:
            self._setup_model()

    def _make_objective(self) -> MICoObjective:
        return MICoObjective(mico_weight=self.mico_weight, beta=self.beta)
