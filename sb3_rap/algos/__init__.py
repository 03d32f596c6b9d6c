from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.policies import MetricCnnPolicy, MetricMlpPolicy, MetricSACPolicy
from sb3_rap.algos.rapsac import RAPSAC

__all__ = ["MetricSAC", "MetricSACPolicy", "MetricCnnPolicy", "MetricMlpPolicy", "RAPSAC"]
