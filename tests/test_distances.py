"""Distances of sb3_rap.nn.distances against values computed by hand."""

import math

import pytest
import torch

from sb3_rap.nn.distances import angle, gaussian_w2, mico_distance, per_dim_gaussian_w2, rap_distance


def t(*rows):
    return torch.tensor(rows, dtype=torch.float32)


def test_angle_hand_values():
    x = t([1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 0.0])
    y = t([0.0, 1.0], [-1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [3.0, 0.0])
    expected = torch.tensor([math.pi / 2, math.pi, math.pi / 4, 0.0, 0.0])
    assert torch.allclose(angle(x, y), expected, atol=1e-6)


@pytest.mark.parametrize(
    "x, y, expected",
    [
        ([0.0, 0.0, 0.0], [1.0, 2.0, 3.0], math.pi / 2),  # zero vector: cos = 0
        ([1.0, 2.0, 3.0], [2.0, 4.0, 6.0], 0.0),  # parallel: 1 - cos^2 <= 0 numerically
        ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], 0.0),  # identical
    ],
)
def test_angle_degenerate_cases_have_finite_gradients(x, y, expected):
    x = torch.tensor([x], requires_grad=True)
    y = torch.tensor([y], requires_grad=True)
    theta = angle(x, y)
    assert theta.item() == pytest.approx(expected, abs=1e-6)
    theta.sum().backward()
    assert torch.isfinite(x.grad).all() and torch.isfinite(y.grad).all()
    d = rap_distance(x, y, k=1e-5)
    x.grad = y.grad = None
    d.sum().backward()
    assert torch.isfinite(x.grad).all() and torch.isfinite(y.grad).all()


def test_angle_gradient_matches_analytic_derivative():
    # theta(x, e1) for x = (cos a, sin a) is a; d theta / d a = 1 along the circle
    a = torch.tensor(0.7, requires_grad=True)
    x = torch.stack([torch.cos(a), torch.sin(a)]).unsqueeze(0)
    angle(x, t([1.0, 0.0])).sum().backward()
    assert a.grad.item() == pytest.approx(1.0, abs=1e-4)


def test_rap_distance_hand_values():
    # ||x||^2 + ||y||^2 + k * theta: (1,0),(0,2) -> 1 + 4 + k*pi/2
    x, y = t([1.0, 0.0]), t([0.0, 2.0])
    assert rap_distance(x, y, k=0.5).item() == pytest.approx(5.0 + 0.5 * math.pi / 2, rel=1e-6)
    # Lemma 5.5: self-distance 2||x||^2
    z = t([3.0, 4.0])
    assert rap_distance(z, z, k=1e-5).item() == pytest.approx(50.0, rel=1e-6)
    assert rap_distance(t([0.0, 0.0]), t([0.0, 0.0]), k=1.0).item() == pytest.approx(math.pi / 2, rel=1e-6)


def test_mico_distance_hand_values():
    x, y = t([1.0, 0.0]), t([0.0, 2.0])
    assert mico_distance(x, y, beta=0.1).item() == pytest.approx(0.5 * 5.0 + 0.1 * math.pi / 2, rel=1e-6)


def test_gaussian_w2_hand_values():
    mu_x, s_x = t([0.0, 0.0]), t([1.0, 1.0])
    mu_y, s_y = t([3.0, 0.0]), t([1.0, 5.0])
    # sqrt(3^2 + 4^2) = 5
    assert gaussian_w2(mu_x, s_x, mu_y, s_y).item() == pytest.approx(5.0, rel=1e-6)
    # per dimension: sqrt(9 + 0) = 3 and sqrt(0 + 16) = 4, mean 3.5
    assert per_dim_gaussian_w2(mu_x, s_x, mu_y, s_y).item() == pytest.approx(3.5, rel=1e-6)


def test_w2_of_identical_gaussians_is_zero_with_finite_gradient():
    mu = torch.tensor([[1.0, 2.0]], requires_grad=True)
    sigma = torch.tensor([[0.5, 0.5]])
    w = gaussian_w2(mu, sigma, mu.detach().clone(), sigma) + per_dim_gaussian_w2(
        mu, sigma, mu.detach().clone(), sigma
    )
    assert w.item() == 0.0
    w.sum().backward()
    assert torch.isfinite(mu.grad).all()


def test_distances_are_fp32_under_bf16_inputs():
    x = torch.randn(4, 8).bfloat16()
    assert rap_distance(x, x.flip(0)).dtype == torch.float32
