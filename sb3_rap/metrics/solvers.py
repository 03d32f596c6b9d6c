"""Banach fixed-point iteration for the metric operators (each a gamma-contraction in the sup norm)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Operator = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class FixedPointResult:
    """The fixed point of a metric operator and how it was reached.

    :param distance: the (S, S) distance matrix d, within ``error_bound`` of the true fixed point
    :param iterations: number of operator applications
    :param residual: ``||F(d_k-1) - d_k-1||_inf`` of the last step
    :param history: the residual of every step, (iterations,)
    :param error_bound: ``gamma / (1 - gamma) * residual``, a bound on ``||d - d*||_inf``
    """

    distance: np.ndarray
    iterations: int
    residual: float
    history: np.ndarray
    error_bound: float


def fixed_point(
    operator: Operator,
    gamma: float,
    n_states: int,
    tol: float = 1e-8,
    max_iter: int = 100_000,
    d0: np.ndarray | None = None,
) -> FixedPointResult:
    """Iterate ``d <- F(d)`` until ``||d_k - d*||_inf <= gamma / (1 - gamma) * ||d_k - d_k-1||_inf``
    (true of any gamma-contraction) is at most ``tol``.

    :param operator: F, mapping an (S, S) array to an (S, S) array; a gamma-contraction
    :param gamma: its contraction factor, in [0, 1)
    :param n_states: S
    :param tol: sup-norm accuracy wanted of the returned distance
    :param max_iter: give up (RuntimeError) after this many steps
    :param d0: start, zeros by default
    """
    if max_iter < 1 or tol <= 0:
        raise ValueError(f"need max_iter >= 1 and tol > 0, got max_iter={max_iter}, tol={tol}")
    d = np.zeros((n_states, n_states)) if d0 is None else np.array(d0, dtype=np.float64)
    factor = gamma / (1.0 - gamma)
    history = []
    for _ in range(max_iter):
        d_new = operator(d)
        history.append(float(np.abs(d_new - d).max()))
        d = d_new
        if factor * history[-1] <= tol:
            return FixedPointResult(d, len(history), history[-1], np.array(history), factor * history[-1])
    raise RuntimeError(
        f"no fixed point within tol={tol:g} after max_iter={max_iter} iterations (last residual "
        f"{history[-1]:.3g}, gamma={gamma}); raise max_iter or tol"
    )
