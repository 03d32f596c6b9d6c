"""The stretch probe of the learning benchmark (`benchmarks/probe_state_stretch.py`): the fraction of an
embedding's variance that a part of the state explains, on values computed by hand."""

import numpy as np
import pytest


@pytest.fixture
def probe(benchmark_module):
    return benchmark_module("probe_state_stretch")


def test_the_explained_fraction_counts_the_variance_along_the_state_over_the_total(probe):
    """By hand: s = (1, -1, 1, -1) and u = (1, 1, -1, -1) are centred and orthogonal; z = (2 s + 3, u) has
    total variance 16 + 4 = 20 about its mean, of which the affine fit from s takes the first column's 16."""
    s = np.array([1.0, -1.0, 1.0, -1.0])
    u = np.array([1.0, 1.0, -1.0, -1.0])
    z = np.column_stack([2 * s + 3, u])
    assert probe.explained_fraction(z, s[:, None]) == pytest.approx(0.8)
    assert probe.explained_fraction(z, np.column_stack([s, u])) == pytest.approx(1.0)
    assert probe.explained_fraction(z, np.column_stack([s * u])) == pytest.approx(0.0, abs=1e-12)
