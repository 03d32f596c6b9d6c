"""PixelSAC: the paper's pixel SAC baseline ("SAC", Sec. 6) with no auxiliary loss."""
from __future__ import annotations

from sb3_rap.algos.metric_sac import MetricSAC


class PixelSAC(MetricSAC):
    """SAC from pixels on the paper's encoder, trained by the critic loss alone (App. B, Table 2).

    It is :class:`MetricSAC` with no objective and no augmentation, named so that a comparison
    changes one word; it takes exactly :class:`MetricSAC`'s arguments.
    """
