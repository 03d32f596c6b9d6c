"""Exact behavioural metrics on finite MDPs (pi-bisimulation, MICo, shift-MICo, RAP), solved to a
tolerance by fixed-point iteration: the oracle for what the networks learn. See docs/metrics.md."""

from sb3_rap.metrics.bisimulation import bisimulation_metric, bisimulation_operator, wasserstein1
from sb3_rap.metrics.learned import (
    LearnedComparison,
    compare_to_exact,
    exact_benchmark_rap_objective,
    pairwise_distances,
    train_metric_encoder,
    train_rap_encoder,
)
from sb3_rap.metrics.mdp import FiniteMDP, Transitions
from sb3_rap.metrics.mico import (
    expected_abs_reward_gap,
    mico_metric,
    mico_operator,
    shift_mico_metric,
    shift_mico_operator,
)
from sb3_rap.metrics.rap import expected_next_states, rap_metric, rap_operator
from sb3_rap.metrics.solvers import FixedPointResult, fixed_point
from sb3_rap.metrics.worlds import chain_world, grid_world, random_mdp

__all__ = [
    "FiniteMDP",
    "FixedPointResult",
    "LearnedComparison",
    "Transitions",
    "bisimulation_metric",
    "bisimulation_operator",
    "chain_world",
    "compare_to_exact",
    "exact_benchmark_rap_objective",
    "expected_abs_reward_gap",
    "expected_next_states",
    "fixed_point",
    "grid_world",
    "mico_metric",
    "mico_operator",
    "pairwise_distances",
    "random_mdp",
    "rap_metric",
    "rap_operator",
    "shift_mico_metric",
    "shift_mico_operator",
    "train_metric_encoder",
    "train_rap_encoder",
    "wasserstein1",
]
