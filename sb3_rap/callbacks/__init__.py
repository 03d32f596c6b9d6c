"""Training callbacks: evaluation on the held-out distraction split, diagnostics of the learned metric,
checkpoints that a killed run resumes from. One concept per module."""

from sb3_rap.callbacks.checkpoint import ResumableCheckpointCallback, latest_checkpoint, load_checkpoint
from sb3_rap.callbacks.diagnostics import MetricDiagnosticsCallback, diagnose
from sb3_rap.callbacks.evaluation import DistractionEvalCallback

__all__ = [
    "DistractionEvalCallback",
    "MetricDiagnosticsCallback",
    "ResumableCheckpointCallback",
    "diagnose",
    "latest_checkpoint",
    "load_checkpoint",
]
