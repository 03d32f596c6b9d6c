"""Collapse diagnostics (effective rank, mean pairwise cosine, per-dimension std, mean squared norm) on hand-made batches."""

from __future__ import annotations

import math

import pytest
import torch

from sb3_rap.nn.collapse import (
    collapse_diagnostics,
    effective_rank,
    mean_dimension_std,
    mean_pairwise_cosine,
    mean_squared_norm,
)


def test_effective_rank_by_hand():
    # centred rows (+-1, 0) and (0, +-2): singular values 2 (sqrt 2 * sqrt 2) and 4 -> p = (1/3, 2/3)
    z = torch.tensor([[1.0, 0.0], [-1.0, 0.0], [0.0, 2.0], [0.0, -2.0]])
    entropy = -(1 / 3) * math.log(1 / 3) - (2 / 3) * math.log(2 / 3)
    assert effective_rank(z) == pytest.approx(math.exp(entropy), rel=1e-9)


def test_effective_rank_of_a_line_an_isotropic_batch_and_a_point():
    direction = torch.tensor([0.6, 0.8, 0.0])
    line = torch.linspace(-1, 1, 16)[:, None] * direction + 5.0  # one direction, offset
    assert effective_rank(line) == pytest.approx(1.0, abs=1e-4)  # float32 input
    assert effective_rank(torch.eye(4) - 0.25) == pytest.approx(
        3.0, rel=1e-6
    )  # centred simplex: 3 equal values
    assert effective_rank(torch.ones(8, 5)) == 0.0


def test_mean_pairwise_cosine_by_hand():
    z = torch.tensor([[1.0, 0.0], [0.0, 2.0], [-3.0, 0.0]])
    # pairs: (0,1) 0, (0,2) -1, (1,2) 0 -> mean -1/3
    assert mean_pairwise_cosine(z) == pytest.approx(-1 / 3)
    assert mean_pairwise_cosine(torch.tensor([[1.0, 1.0], [2.0, 2.0]])) == pytest.approx(1.0)


def test_dimension_std_by_hand():
    z = torch.tensor([[0.0, 1.0], [2.0, 1.0]])
    assert mean_dimension_std(z) == pytest.approx(0.5)  # stds (1, 0)


def test_squared_norm_by_hand():
    z = torch.tensor([[3.0, 4.0], [1.0, 0.0]])
    assert mean_squared_norm(z) == pytest.approx(13.0)  # (25 + 1) / 2


def test_collapse_diagnostics_keys_and_bad_shape():
    logs = collapse_diagnostics(torch.randn(10, 4, generator=torch.Generator().manual_seed(0)))
    assert set(logs) == {"effective_rank", "mean_cosine", "dimension_std", "squared_norm"}
    with pytest.raises(ValueError, match="B >= 2"):
        collapse_diagnostics(torch.zeros(1, 4))
