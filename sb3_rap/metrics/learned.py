"""Learned embedding distances beside the exact metric, and an objective-only trainer on a finite MDP.

What is compared: distinct pairs (i < j) only. The embedding distance of Def. 5.4,
``||x||^2 + ||y||^2 + k theta(x, y)``, fixes the self-distance to ``2 ||x||^2`` (Lemma 5.5), a
function of the same norms that the off-diagonal distances use, so the learned diagonal is not a
free estimate of the exact (also non-zero) RAP self-distance. The embedding form also cannot
represent every distance matrix, so the rank agreement (Spearman) is the headline figure; the
value-bound violation rate checks the scale.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import gymnasium as gym
import numpy as np
import torch
from scipy.stats import spearmanr
from stable_baselines3.common.utils import polyak_update

from sb3_rap.metrics.mdp import FiniteMDP
from sb3_rap.metrics.rap import rap_metric
from sb3_rap.nn.encoders import VectorEncoder
from sb3_rap.objectives.base import AuxiliaryObjective, MetricBatch
from sb3_rap.objectives.rap import RAPObjective

Distance = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]
EncoderT = TypeVar("EncoderT", bound=torch.nn.Module)


@dataclass(frozen=True)
class LearnedComparison:
    """A learned distance matrix next to the exact one.

    :param learned: embedding distances d(phi(s_i), phi(s_j)), (S, S)
    :param exact: the exact metric, (S, S)
    :param spearman: Spearman rank correlation of the two over distinct pairs i < j
    :param violation_rate: fraction of distinct pairs with ``|V(s_i) - V(s_j)| > learned[i, j]``
    """

    learned: np.ndarray
    exact: np.ndarray
    spearman: float
    violation_rate: float


def pairwise_distances(embeddings: torch.Tensor, distance: Distance) -> np.ndarray:
    """``distance(z_i, z_j)`` for all pairs of rows of ``embeddings`` (S, n), as an (S, S) array.

    :param embeddings: one embedding per state
    :param distance: batched distance on embedding rows, e.g. ``sb3_rap.nn.distances.rap_distance``
    """
    n = embeddings.shape[0]
    x = embeddings[:, None, :].expand(n, n, -1)
    y = embeddings[None, :, :].expand(n, n, -1)
    return distance(x, y).detach().double().cpu().numpy()


def compare_to_exact(
    model: Any,
    observations: np.ndarray,
    mdp: FiniteMDP,
    distance: Distance | None = None,
    exact: np.ndarray | None = None,
) -> LearnedComparison:
    """The learned distance matrix of ``model`` on one observation per state, beside the exact metric.

    :param model: a trained RAPSAC (any MetricSAC: its online encoder ``model.policy.encoder`` is used)
        or any callable mapping a batch of observations (tensor) to embeddings
    :param observations: observation of state s at row s, (S, ...)
    :param mdp: the MDP the observations render, for V^pi and the default exact metric
    :param distance: embedding distance; None for a metric method (RAPSAC, MICoSAC, DBCSAC), which
        uses its objective's ``distance`` (RAPSAC: ``rap_distance(x, y, k)`` with its current k)
    :param exact: the exact distance matrix to compare with; exact RAP (``rap_metric``) by default
    """
    if len(observations) != mdp.n_states:
        raise ValueError(f"need one observation per state ({mdp.n_states}), got {len(observations)}")
    if distance is None:
        if getattr(model, "objective", None) is None:
            raise ValueError("pass distance=..., the embedding distance the model was trained with")
        distance = model.objective.distance
    with torch.no_grad():
        if hasattr(model, "policy"):
            obs = torch.as_tensor(observations, device=model.device)
            z = model.policy.embed(obs)
        else:
            z = model(torch.as_tensor(observations))
    learned = pairwise_distances(z, distance)
    exact = rap_metric(mdp).distance if exact is None else np.asarray(exact, dtype=np.float64)
    i, j = np.triu_indices(mdp.n_states, k=1)
    v = mdp.value()
    return LearnedComparison(
        learned=learned,
        exact=exact,
        spearman=float(spearmanr(learned[i, j], exact[i, j]).statistic),
        violation_rate=float(np.mean(np.abs(v[i] - v[j]) > learned[i, j])),
    )


def train_rap_encoder(
    mdp: FiniteMDP,
    observations: np.ndarray,
    steps: int = 2000,
    features_dim: int = 8,
    hidden: int = 64,
    angle_weight: float = 10.0,
    learning_rate: float = 3e-4,
    batch_size: int = 256,
    encoder_tau: float = 0.05,
    seed: int = 0,
) -> VectorEncoder:
    """Train a ``VectorEncoder`` with the RAP objective alone (Eq. 15 with the learned reward and
    dynamics heads, next-state term from the target encoder as in ``RAPSAC``'s default) on
    transitions ``(s, a ~ pi, r, s')`` sampled from ``mdp``: :func:`train_metric_encoder` with
    vector observations.

    :param mdp: the MDP to sample from
    :param observations: vector observation of state s at row s, (S, d)
    :param steps: gradient steps
    :param features_dim: embedding size n
    :param hidden: width of the encoder's hidden layer and of the heads
    :param angle_weight: k of Def. 5.4
    :param learning_rate: Adam learning rate
    :param batch_size: transitions per step
    :param encoder_tau: soft-update rate of the target encoder (tau_phi)
    :param seed: seeds torch (networks, pairing) and the sampling
    """
    torch.manual_seed(seed)
    obs = torch.as_tensor(observations, dtype=torch.float32)
    space = gym.spaces.Box(-np.inf, np.inf, tuple(obs.shape[1:]), np.float32)
    encoder = VectorEncoder(space, features_dim, hidden=(hidden,))
    objective = exact_benchmark_rap_objective(features_dim, mdp.n_actions, angle_weight, hidden)
    return train_metric_encoder(
        mdp,
        encoder,
        objective,
        lambda states, rng: obs[states],
        steps=steps,
        learning_rate=learning_rate,
        batch_size=batch_size,
        encoder_tau=encoder_tau,
        seed=seed,
    )


def exact_benchmark_rap_objective(
    features_dim: int,
    n_actions: int,
    angle_weight: float,
    hidden: int,
    form: str = "square",
    metric_units: str = "fixed",
) -> RAPObjective:
    """The RAP objective of the learned-against-exact comparison, with the paper's plain dynamics head,
    with which docs/learning.md section 5 was measured: Eq. 15's square (``form="square"``, weight 0.5),
    or a form with a gradient linear in the distances (``"root"``, or ``"scaled_square"``, the form of
    ``RAPSAC``'s default) at the default's weight 0.1; ``metric_units="fitted"`` measures Def. 5.4's
    parts in fitted units (``angle_weight`` the angle unit before the first fit), as ``RAPSAC``'s default."""
    rap_coef = 0.5 if form == "square" else 0.1
    return RAPObjective(
        features_dim,
        n_actions,
        rap_coef=rap_coef,
        angle_weight=angle_weight,
        form=form,
        hidden=hidden,
        residual_dynamics=False,
        metric_units=metric_units,
    )


def train_metric_encoder(
    mdp: FiniteMDP,
    encoder: EncoderT,
    objective: AuxiliaryObjective,
    observe: Callable[[np.ndarray, np.random.Generator], torch.Tensor],
    steps: int = 2000,
    learning_rate: float = 3e-4,
    batch_size: int = 256,
    encoder_tau: float = 0.05,
    seed: int = 0,
) -> EncoderT:
    """Train ``encoder`` with an auxiliary objective alone (RAP's, MICo's, ...; no RL) on transitions
    ``(s, a ~ pi, r, s')`` sampled from ``mdp``.

    As in ``MetricSAC``: one pass of the online encoder on s, a target encoder (soft-updated with
    ``encoder_tau`` each step) for ``phi_bar(s')`` and ``phi_bar(s)``, one optimiser over encoder and
    heads. Actions are fed one-hot. Rewards carry the MDP's own noise (``mdp.reward_var``), the noise the
    exact metrics and ``reward_variance`` account for.

    :param mdp: the MDP to sample from
    :param encoder: the encoder phi to train, observations -> (B, n)
    :param objective: the objective, built for n and ``mdp.n_actions``
    :param observe: ``observe(states, rng)``: observations of a batch of state indices (e.g. rows of a
        table, or renders over a random background)
    :param steps: gradient steps
    :param learning_rate: Adam learning rate
    :param batch_size: transitions per step
    :param encoder_tau: soft-update rate of the target encoder (tau_phi)
    :param seed: seeds torch (networks, pairing) and the sampling
    :return: the trained online encoder
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    target = copy.deepcopy(encoder).requires_grad_(False)
    optimizer = torch.optim.Adam([*encoder.parameters(), *objective.parameters()], lr=learning_rate)
    one_hot = torch.eye(mdp.n_actions)
    for _ in range(steps):
        sample = mdp.sample(batch_size, rng)
        obs, next_obs = observe(sample.states, rng), observe(sample.next_states, rng)
        with torch.no_grad():
            z_target, z_next = target(torch.cat([obs, next_obs])).split(batch_size)
        batch = MetricBatch(
            z=encoder(obs),
            z_next=z_next,
            z_target=z_target,
            actions=one_hot[sample.actions],
            rewards=torch.as_tensor(sample.rewards, dtype=torch.float32)[:, None],
            dones=torch.zeros(batch_size, 1),
            gamma=mdp.gamma,
        )
        loss, _ = objective(batch)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        polyak_update(encoder.parameters(), target.parameters(), encoder_tau)
    return encoder
