"""PixelSAC: the paper's pixel SAC baseline ("SAC", Sec. 6) with no auxiliary loss."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.type_aliases import GymEnv

from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.policies import MetricSACPolicy
from sb3_rap.validation import check_call


class PixelSAC(MetricSAC):
    """SAC from pixels on the paper's encoder, trained by the critic loss alone (App. B, Table 2).

    It is :class:`MetricSAC` with no objective and no augmentation, named so that a comparison
    changes one word; it takes exactly :class:`MetricSAC`'s arguments.
    """

    def __init__(self, policy: str | type[MetricSACPolicy], env: GymEnv | str, **kwargs: Any) -> None:
        check_call(PixelSAC, self, locals())  # a misspelt keyword names PixelSAC, not MetricSAC.__init__
        super().__init__(policy, env, **kwargs)
