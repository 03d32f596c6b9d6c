"""The fixed-point iteration: stopping rule, reports, failure."""

import numpy as np
import pytest

from sb3_rap.metrics import fixed_point


def test_affine_contraction_converges_to_its_fixed_point():
    # F(d) = 0.5 d + 1 has the fixed point 2; from 0 the residuals are 1, 0.5, 0.25, ...
    result = fixed_point(lambda d: 0.5 * d + 1.0, gamma=0.5, n_states=3, tol=1e-6)
    assert np.abs(result.distance - 2.0).max() <= result.error_bound <= 1e-6
    assert result.iterations == len(result.history)
    assert result.residual == result.history[-1]
    np.testing.assert_allclose(result.history, 0.5 ** np.arange(result.iterations))
    # stopped at the first step whose bound gamma / (1 - gamma) * residual is below tol
    assert result.history[-2] > 1e-6


def test_start_point_is_used():
    result = fixed_point(lambda d: 0.5 * d + 1.0, gamma=0.5, n_states=2, d0=np.full((2, 2), 2.0))
    assert result.iterations == 1 and result.residual == 0.0


def test_no_convergence_raises_with_the_fix():
    with pytest.raises(RuntimeError, match="after max_iter=5 iterations.*raise max_iter or tol"):
        fixed_point(lambda d: 0.99 * d + 1.0, gamma=0.99, n_states=2, tol=1e-8, max_iter=5)


@pytest.mark.parametrize("kwargs", [dict(max_iter=0), dict(tol=0.0)])
def test_bad_arguments(kwargs):
    with pytest.raises(ValueError, match="max_iter >= 1 and tol > 0"):
        fixed_point(lambda d: d, gamma=0.5, n_states=2, **kwargs)
