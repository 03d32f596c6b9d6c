from sb3_rap.algos.dbcsac import DBCSAC
from sb3_rap.algos.drqsac import DrQSAC
from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.micosac import MICoSAC
from sb3_rap.algos.pixelsac import PixelSAC
from sb3_rap.algos.policies import MetricCnnPolicy, MetricMlpPolicy, MetricSACPolicy
from sb3_rap.algos.rapsac import RAPSAC
from sb3_rap.algos.registry import ALGORITHMS, Algorithm, register

__all__ = [
    "ALGORITHMS",
    "DBCSAC",
    "RAPSAC",
    "Algorithm",
    "DrQSAC",
    "MICoSAC",
    "MetricCnnPolicy",
    "MetricMlpPolicy",
    "MetricSAC",
    "MetricSACPolicy",
    "PixelSAC",
    "register",
]
