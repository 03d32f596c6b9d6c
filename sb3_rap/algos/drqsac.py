"""DrQSAC: SAC with DrQ's image augmentation (Yarats et al. 2021), a peer of RAP in the paper (Sec. 6)."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
from stable_baselines3.common.type_aliases import GymEnv

from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.policies import MetricSACPolicy
from sb3_rap.nn.augment import random_shift
from sb3_rap.validation import DRQSAC_RULES, Rule, check_call


class DrQSAC(MetricSAC):
    """SAC from pixels with DrQ's random-shift augmentation and no metric loss.

    Each gradient step draws ``n_augmentations`` random shifts of the observations and of the
    next observations, independently per sample: the TD target is averaged over the K
    next-observation copies and the critic loss over the M observation copies (DrQ's K = M = 2;
    here K = M). The actor and alpha see the first observation copy. See :class:`MetricSAC`.

    Vector observations (``MlpPolicy``) have nothing to shift: they pass unchanged, and DrQSAC
    is then SAC with M identical copies.

    :param policy: "CnnPolicy", "MlpPolicy" or a policy class
    :param env: environment or its id
    :param image_pad: replicate padding of the random shift, in pixels (DrQ: 4 for 84x84)
    :param n_augmentations: K = M, augmented copies per batch (DrQ: 2)
    :param kwargs: everything :class:`MetricSAC` takes
    """

    argument_rules: ClassVar[dict[str, Rule]] = DRQSAC_RULES

    def __init__(
        self,
        policy: str | type[MetricSACPolicy],
        env: GymEnv | str,
        image_pad: int = 4,
        n_augmentations: int = 2,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        check_call(DrQSAC, self, locals())
        super().__init__(policy, env, _init_setup_model=False, **kwargs)
        space = getattr(self, "observation_space", None)  # none yet when load() builds the model without env
        shape: tuple[int, ...] = space.shape if space is not None else ()
        if len(shape) == 3 and image_pad >= min(shape[1:]):  # a shift by the whole image leaves no content
            raise ValueError(
                f"{type(self).__name__}: image_pad must be an integer in [0, {min(shape[1:]) - 1}] for "
                f"{shape[1]}x{shape[2]} images, got {image_pad} (DrQ: 4 for 84x84)"
            )
        self.image_pad = int(image_pad)
        self.n_augmentations = int(n_augmentations)
        if _init_setup_model:
            self._setup_model()

    def _augment(self, observations: th.Tensor) -> th.Tensor:
        """Random shift of image batches (B, C, H, W); vector batches pass unchanged."""
        if observations.dim() != 4:
            return observations
        return random_shift(observations, self.image_pad)
