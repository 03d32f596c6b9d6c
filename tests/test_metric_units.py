"""The fitted units of Def. 5.4's norm and angle parts (sb3_rap/nn/metric_units.py)."""

from __future__ import annotations

import math

import pytest
import torch

from sb3_rap.nn.distances import angle
from sb3_rap.nn.losses import rap_loss
from sb3_rap.nn.metric_units import MetricUnits, nonnegative_fit, scale_fit
from sb3_rap.objectives import rap as rap_module
from sb3_rap.objectives.base import MetricBatch
from sb3_rap.objectives.rap import RAPObjective


def _moments(a, b, y):
    return torch.stack([(a * a).mean(), (a * b).mean(), (b * b).mean(), (a * y).mean(), (b * y).mean()])


def test_nonnegative_fit_solves_the_two_unit_least_squares_by_hand():
    # a = (1, 0, 1), b = (0, 1, 1), y = (2, 3, 5) = 2a + 3b: moments (2/3, 1/3, 2/3, 7/3, 8/3)
    a, b = torch.tensor([1.0, 0.0, 1.0]), torch.tensor([0.0, 1.0, 1.0])
    fit = nonnegative_fit(_moments(a, b, 2 * a + 3 * b))
    torch.testing.assert_close(fit, torch.tensor([2.0, 3.0]), rtol=1e-6, atol=1e-6)
    # y = (-1, 1, 0) = -a + b: the unconstrained c = -1 is ruled out; with c = 0, k = E by / E b^2 = 1/2
    fit = nonnegative_fit(_moments(a, b, -a + b))
    torch.testing.assert_close(fit, torch.tensor([0.0, 0.5]), rtol=1e-6, atol=1e-6)
    # y = -(a + b): both units would be negative; (0, 0) is the nonnegative minimiser
    torch.testing.assert_close(nonnegative_fit(_moments(a, b, -(a + b))), torch.zeros(2))
    # collinear parts (b = a) stay finite
    assert torch.isfinite(nonnegative_fit(_moments(a, a, 4 * a))).all()


def test_scale_fit_keeps_def_5_4_ratio_and_fits_one_unit_by_hand():
    # a = (1, 2), b = (1, 0), k = 2: x = a + 2b = (3, 2); y = (3, 4): s = E xy / E x^2 = 17 / 13
    a, b, y = torch.tensor([1.0, 2.0]), torch.tensor([1.0, 0.0]), torch.tensor([3.0, 4.0])
    torch.testing.assert_close(scale_fit(_moments(a, b, y), 2.0), torch.tensor([17 / 13, 34 / 13]))
    # y = -x: the unconstrained s = -1 is ruled out, s = 0
    torch.testing.assert_close(scale_fit(_moments(a, b, -(a + 2 * b)), 2.0), torch.zeros(2))
    units = MetricUnits(initial_angle_weight=2.0, fixed_ratio=True)
    torch.testing.assert_close(units.units(), torch.tensor([1.0, 2.0]))  # Def. 5.4 before a batch
    units.update(a, b, y)
    torch.testing.assert_close(units.units(), torch.tensor([17 / 13, 34 / 13]))


def test_metric_units_start_as_def_5_4_and_follow_running_moments():
    units = MetricUnits(initial_angle_weight=10.0)
    torch.testing.assert_close(units.units(), torch.tensor([1.0, 10.0]))
    a, b = torch.tensor([1.0, 0.0, 1.0]), torch.tensor([0.0, 1.0, 1.0])
    units.update(a, b, 2 * a + 3 * b)  # the first batch's moments, as they are
    torch.testing.assert_close(units.units(), torch.tensor([2.0, 3.0]), rtol=1e-5, atol=1e-5)
    units.update(a, b, 4 * a + 6 * b)  # moments E ay, E by move by 1 - momentum towards twice theirs
    torch.testing.assert_close(units.units(), torch.tensor([2.02, 3.03]), rtol=1e-5, atol=1e-5)
    state = units.state_dict()  # saved with the model
    restored = MetricUnits(initial_angle_weight=10.0)
    restored.load_state_dict(state)
    torch.testing.assert_close(restored.units(), units.units())


def _batch():
    g = torch.Generator().manual_seed(3)
    z = torch.randn(4, 3, generator=g, requires_grad=True)
    return MetricBatch(
        z=z,
        z_next=torch.randn(4, 3, generator=g),
        z_target=torch.randn(4, 3, generator=g),
        actions=torch.rand(4, 2, generator=g) * 2 - 1,
        rewards=torch.randn(4, 1, generator=g) * 3,
        dones=torch.zeros(4, 1),
        gamma=0.9,
    )


def test_rap_objective_fits_its_units_to_the_batch_then_measures_both_distances_in_them(monkeypatch):
    """metric_units="fitted": the first batch's (c, k) are the nonnegative least-squares fit of
    ``c x_norm + k x_angle`` to the signed root of Eq. 15's target, and the loss is Eq. 15's scaled square
    of ``d = c (||z_i||^2 + ||z_j||^2) + k theta`` against the same form of the predicted next states."""
    perm = torch.tensor([2, 0, 3, 1])
    monkeypatch.setattr(rap_module, "random_pairs", lambda n, device: perm)
    objective = RAPObjective(3, 2, hidden=8, form="scaled_square", metric_units="fitted")
    batch = _batch()
    _, logs = objective(batch)

    mu_n = objective.dynamics_head(batch.z_target, batch.actions)[0].detach()
    s = objective.reward_head(batch.z)[1][:, 0].detach()
    r = batch.rewards[:, 0]
    z = batch.z.detach()
    norm_now, angle_now = z.pow(2).sum(1) + z[perm].pow(2).sum(1), angle(z, z[perm])
    norm_next, angle_next = mu_n.pow(2).sum(1) + mu_n[perm].pow(2).sum(1), angle(mu_n, mu_n[perm])
    target = (r - r[perm]) ** 2 - s**2 - s[perm] ** 2
    root = target.sign() * target.abs().sqrt()
    a, b = norm_now - 0.9 * norm_next, angle_now - 0.9 * angle_next
    c, k = nonnegative_fit(_moments(a, b, root)).tolist()
    torch.testing.assert_close(objective.units.units(), torch.tensor([c, k]), rtol=1e-5, atol=1e-6)
    logged = torch.stack([logs["norm_unit"], logs["angle_unit"]])
    objective(_batch())  # the next batch moves the units; the first batch's log keeps its own
    torch.testing.assert_close(logged, torch.tensor([c, k]), rtol=1e-5, atol=1e-6)
    objective.units.fitted.copy_(torch.tensor([c, k]))
    expected = rap_loss(
        c * norm_now + k * angle_now,
        c * norm_next + k * angle_next,
        r,
        r[perm],
        s,
        s[perm],
        0.9,
        form="scaled_square",
    )
    assert logs["rap_loss"].item() == pytest.approx(expected.item(), rel=1e-5)
    # distance() reads the same units
    x, y = torch.tensor([[3.0, 0.0, 0.0]]), torch.tensor([[0.0, 1.0, 0.0]])
    assert objective.distance(x, y).item() == pytest.approx(c * 10.0 + k * math.pi / 2, rel=1e-5)
    objective.eval()  # evaluation does not move the units
    objective(_batch())
    torch.testing.assert_close(objective.units.units(), torch.tensor([c, k]), rtol=1e-5, atol=1e-6)


def test_fitted_units_remove_the_pull_on_the_norms_that_fixed_units_have(monkeypatch):
    """The mechanism (docs/learning.md 1l). A still system (each next state is the state itself) with
    small reward gaps: in fixed units Eq. 15 pulls every norm inwards (the loss grows along z); with the
    units fitted, the least-squares fit's condition on c is the condition for no radial pull (the
    square-root form, whose residual is the fit's, makes it exact)."""
    perm = torch.roll(torch.arange(64), 1)
    monkeypatch.setattr(rap_module, "random_pairs", lambda n, device: perm)
    g = torch.Generator().manual_seed(0)
    z = torch.nn.functional.layer_norm(torch.randn(64, 8, generator=g), (8,))
    rewards = 0.1 * torch.randn(64, 1, generator=g)

    def radial_pull(metric_units: str) -> float:
        objective = RAPObjective(
            8,
            1,
            hidden=8,
            rap_coef=1.0,
            reward_coef=0.0,
            dynamics_coef=0.0,
            form="root",
            metric_units=metric_units,
            learned_dynamics=False,
            reward_correction=False,
        )
        leaf = z.clone().requires_grad_(True)
        batch = MetricBatch(
            z=leaf,
            z_next=z.clone(),
            z_target=z.clone(),
            actions=torch.zeros(64, 1),
            rewards=rewards,
            dones=torch.zeros(64, 1),
            gamma=0.9,
        )
        loss, _ = objective(batch)
        (grad,) = torch.autograd.grad(loss, leaf)
        return float((grad * leaf.detach()).sum())  # > 0: descent shrinks the norms

    assert radial_pull("fixed") > 1.0
    assert abs(radial_pull("fitted")) < 1e-4
    # one unit for Def. 5.4 (ratio k kept): its fit zeroes the pull along (c, k) together, not along c
    # alone, so some pull is left, far below the fixed unit's
    assert abs(radial_pull("scaled")) < 1e-3 * radial_pull("fixed")


def test_fitted_units_need_the_rap_next_state_distance_and_a_numeric_first_angle_unit():
    with pytest.raises(ValueError, match="next_state_distance='rap'"):
        RAPObjective(3, 2, metric_units="fitted", next_state_distance="w2")
    with pytest.raises(ValueError, match="a number for angle_weight"):
        RAPObjective(3, 2, metric_units="fitted", angle_weight="auto")
    with pytest.raises(ValueError, match="metric_units='scaled'"):
        RAPObjective(3, 2, metric_units="scaled", next_state_distance="w2")
    with pytest.raises(ValueError, match="metric_units must be one of"):
        RAPObjective(3, 2, metric_units="learned")
