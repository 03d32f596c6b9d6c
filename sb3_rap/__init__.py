"""sb3-rap: robust behavioural-metric representation learning (RAP) for Stable-Baselines3."""

from sb3_rap.algos import DBCSAC, RAPSAC, DrQSAC, MetricSAC, MICoSAC, PixelSAC

__version__ = "0.1.0"
__all__ = ["DBCSAC", "RAPSAC", "DrQSAC", "MICoSAC", "MetricSAC", "PixelSAC", "__version__"]
