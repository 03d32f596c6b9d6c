"""What the encoder learned, measured on replay batches. For every MetricSAC: whether the embeddings
still spread in many directions (effective rank, mean pairwise cosine, per-dimension std). Beside them,
what the objective reports of itself (``AuxiliaryObjective.diagnostics``: for a learned metric the
distance between embeddings, how often the value bound of paper Thm 5.3 fails, its heads)."""

from __future__ import annotations

import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from torch import Tensor

from sb3_rap.callbacks.schedule import StepSchedule
from sb3_rap.nn.collapse import collapse_diagnostics
from sb3_rap.objectives.base import DiagnosticBatch


def require_embedding(model) -> None:
    """:raises ValueError: for a model that is not a MetricSAC (no ``policy.embed``)"""
    if not hasattr(getattr(model, "policy", None), "embed"):
        raise ValueError(
            f"diagnostics need a MetricSAC whose policy embeds observations; got {type(model).__name__}"
        )


def diagnose(model, observations: Tensor, actions: Tensor, next_observations: Tensor) -> dict[str, float]:
    """Diagnostics of a MetricSAC's encoder on one batch (no gradient).

    ``V(s) = min_k Q_k(phi(s), a) - alpha log pi(a | s)`` with ``a ~ pi(. | s)``, the soft value that
    the critic's TD target uses; pairs are ``(i, perm(i))`` of a random permutation, as in training.

    :param model: a :class:`~sb3_rap.algos.MetricSAC`
    :param observations: batch of observations (as the replay buffer returns them)
    :param actions: the batch's actions
    :param next_observations: the batch's next observations
    :return: ``effective_rank``, ``mean_cosine``, ``dimension_std``, ``squared_norm`` of phi(s) (every method), then the
        objective's own (for a learned metric, RAP, MICo, DBC: ``distance_{mean,std,min,max}``,
        ``value_gap_mean``, ``bound_violation_rate``, and its heads', e.g. ``reward_sigma_mean``, ``dynamics_mse``)
    """
    require_embedding(model)
    objective, policy = model.objective, model.policy
    with th.no_grad():
        z = policy.embed(observations).float()
        collapse = collapse_diagnostics(z)
        if objective is None or not objective.learns_distance:  # draws nothing from the random streams
            return collapse
        z_bar = policy.embed(observations, target=True).float()
        j = th.randperm(z.shape[0], device=z.device)
        pi_actions, log_prob = policy.actor.action_log_prob_from_features(z)
        q = policy.min_q(policy.critic, z, pi_actions).reshape(-1)
        values = q - model.entropy_coefficient().reshape(()) * log_prob.reshape(-1)
        z_next = policy.embed(next_observations, target=True).float()
        batch = DiagnosticBatch(z=z, z_target=z_bar, z_next=z_next, actions=actions, values=values, pairs=j)
        return {**collapse, **objective.diagnostics(batch)}


class MetricDiagnosticsCallback(BaseCallback):
    """Every ``log_freq`` agent steps (once the replay buffer holds a batch), log :func:`diagnose`
    of a replay batch as ``diagnostics/<name>``; for every MetricSAC, with or without a learned metric.

    :param log_freq: agent steps between diagnostics
    :param batch_size: transitions per diagnostic batch (None: the model's batch size)
    :param verbose: verbosity
    """

    model: OffPolicyAlgorithm  # a MetricSAC (checked by _init_callback)

    def __init__(self, log_freq: int, batch_size: int | None = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.schedule = StepSchedule(log_freq, "log_freq")
        self.batch_size = batch_size
        self.last: dict[str, float] = {}

    def _init_callback(self) -> None:
        require_embedding(self.model)

    def _on_training_start(self) -> None:
        self.schedule.start(self.num_timesteps)

    def _on_step(self) -> bool:
        batch_size = self.batch_size or self.model.batch_size
        buffer = self.model.replay_buffer
        assert buffer is not None  # made with the model
        if buffer.size() >= batch_size and self.schedule.due(self.num_timesteps):
            data = buffer.sample(batch_size, env=self.model.get_vec_normalize_env())
            self.last = diagnose(self.model, data.observations, data.actions, data.next_observations)
            for key, value in self.last.items():
                self.logger.record(f"diagnostics/{key}", value)
        return True
