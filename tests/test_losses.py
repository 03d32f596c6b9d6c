"""Losses of sb3_rap.nn.losses and the RAP objective against values computed by hand."""

import math

import pytest
import torch

from sb3_rap.nn.distances import per_dim_gaussian_w2, rap_distance
from sb3_rap.nn.losses import gaussian_nll, rap_loss, signed_root
from sb3_rap.objectives import rap as rap_module
from sb3_rap.objectives.base import MetricBatch
from sb3_rap.objectives.rap import RAPObjective


def test_gaussian_nll_hand_values():
    # 0.5 * ((1 - 0) / 2)^2 + log 2 and 0.5 * 0 + log 1 -> mean
    target, mu, sigma = torch.tensor([1.0, 3.0]), torch.tensor([0.0, 3.0]), torch.tensor([2.0, 1.0])
    expected = ((0.5 * 0.25 + math.log(2.0)) + 0.0) / 2
    assert gaussian_nll(target, mu, sigma).item() == pytest.approx(expected, rel=1e-6)


def test_gaussian_nll_minimum_is_at_the_true_std():
    # E[NLL] over x ~ N(0, 0.3^2) is minimised at sigma = 0.3
    x = torch.randn(200_000) * 0.3
    sigmas = torch.tensor([0.1, 0.2, 0.3, 0.4, 0.6])
    nll = torch.stack([gaussian_nll(x, torch.zeros_like(x), torch.full_like(x, s)) for s in sigmas])
    assert sigmas[nll.argmin()].item() == pytest.approx(0.3)


def test_signed_root_hand_values():
    # sqrt(9) = 3, -sqrt(4) = -2, 0 stays 0
    assert signed_root(torch.tensor([9.0, -4.0, 0.0])).tolist() == [3.0, -2.0, 0.0]


def test_rap_loss_hand_values():
    # pair 1: d=3, d_next=2, gamma=0.5 -> (3 - 1)^2 = 4 ; target 2^2 - 0.5^2 - 1^2 = 2.75 ; (4 - 2.75)^2 = 1.5625
    # pair 2: d=1, d_next=0 -> 1 ; target 0 - 0 - 0 = 0 ; 1
    d, d_next = torch.tensor([3.0, 1.0]), torch.tensor([2.0, 0.0])
    r_i, r_j = torch.tensor([1.0, 0.0]), torch.tensor([-1.0, 0.0])
    s_i, s_j = torch.tensor([0.5, 0.0]), torch.tensor([1.0, 0.0])
    assert rap_loss(d, d_next, r_i, r_j, s_i, s_j, 0.5).item() == pytest.approx((1.5625 + 1.0) / 2)
    # without reward correction the target is 4: (4 - 4)^2 = 0 and 1
    assert rap_loss(d, d_next, r_i, r_j, s_i, s_j, 0.5, reward_correction=False).item() == pytest.approx(0.5)
    # Huber: |4 - 2.75| = 1.25 > 1 -> 0.75 ; |1 - 0| = 1 -> 0.5 * 1 = 0.5
    assert rap_loss(d, d_next, r_i, r_j, s_i, s_j, 0.5, huber=True).item() == pytest.approx((0.75 + 0.5) / 2)


def test_rap_loss_signed_square_has_only_the_operators_root():
    # gamma = 0.5, d_next = 6, Delta r = 2, no sigma: target 4.
    # d = 1: x = 1 - 3 = -2 is Eq. 15's second root, (4 - 4)^2 = 0; signed: (-4 - 4)^2 = 64
    # d = 5: x = +2 is the operator's root, 0 in both forms
    d_next, r_i, r_j, s = torch.tensor([6.0, 6.0]), torch.tensor([2.0, 2.0]), torch.zeros(2), torch.zeros(2)
    d = torch.tensor([1.0, 5.0], requires_grad=True)
    assert rap_loss(d, d_next, r_i, r_j, s, s, 0.5).item() == pytest.approx(0.0)
    signed = rap_loss(d, d_next, r_i, r_j, s, s, 0.5, form="signed_square")
    assert signed.item() == pytest.approx(64 / 2)
    # from x = -2 the signed loss raises d: d/dd of (x|x| - 4)^2 / 2 = (x|x| - 4) * 2|x| = -8 * 4 = -32
    signed.backward()
    assert d.grad.tolist() == pytest.approx([-32.0, 0.0])
    # where x >= 0 both forms agree: pair 1 of the hand values above, (4 - 2.75)^2
    one = [torch.tensor([v]) for v in (3.0, 2.0, 1.0, -1.0, 0.5, 1.0)]
    assert rap_loss(*one, 0.5, form="signed_square").item() == pytest.approx(1.5625)


def test_rap_loss_root_form_fits_x_to_the_targets_root():
    # the signed-square test's pairs: target 4, root 2; x = -2 and +2: ((-2 - 2)^2 + 0) / 2 = 8
    d_next, r_i, r_j, s = torch.tensor([6.0, 6.0]), torch.tensor([2.0, 2.0]), torch.zeros(2), torch.zeros(2)
    d = torch.tensor([1.0, 5.0], requires_grad=True)
    loss = rap_loss(d, d_next, r_i, r_j, s, s, 0.5, form="root")
    assert loss.item() == pytest.approx(8.0)
    loss.backward()  # d/dd of (x - 2)^2 / 2 = x - 2: linear in x, where Eq. 15's is cubic
    assert d.grad.tolist() == pytest.approx([-4.0, 0.0])
    # x = 3 - 0.5 * 2 = 2, target 4 - 0.25 - 1 = 2.75: (2 - sqrt(2.75))^2
    one = [torch.tensor([v]) for v in (3.0, 2.0, 1.0, -1.0, 0.5, 1.0)]
    assert rap_loss(*one, 0.5, form="root").item() == pytest.approx((2 - 2.75**0.5) ** 2)
    # a target <= 0 (equal rewards, sigmas 1 and 1: 0 - 1 - 1 = -2) asks for x = 0, Eq. 15's minimiser too
    equal = [torch.tensor([v]) for v in (3.0, 2.0, 1.0, 1.0, 1.0, 1.0)]
    assert rap_loss(*equal, 0.5, form="root").item() == pytest.approx(4.0)
    with pytest.raises(ValueError, match="form must be one of"):
        rap_loss(*equal, 0.5, form="cube")


def test_rap_loss_scaled_square_hand_values():
    # the signed-square test's pairs: target 4 and 4, so m = mean |target| = 4; x = -2 and +2
    # pair 1: (x|x| - 4)^2 / (4 (x^2 + m)) = 64 / 32 = 2 ; pair 2: 0 -> mean 1
    d_next, r_i, r_j, s = torch.tensor([6.0, 6.0]), torch.tensor([2.0, 2.0]), torch.zeros(2), torch.zeros(2)
    d = torch.tensor([1.0, 5.0], requires_grad=True)
    loss = rap_loss(d, d_next, r_i, r_j, s, s, 0.5, form="scaled_square")
    assert loss.item() == pytest.approx(1.0)
    loss.backward()  # (x|x| - 4) |x| / (x^2 + m) / 2 = -8 * 2 / 8 / 2 = -1: the scale has no gradient
    assert d.grad.tolist() == pytest.approx([-1.0, 0.0])


def test_rap_loss_operator_square_hand_values():
    # x = d - 0.9 d_next = 0.1, -0.4, 2.1; targets (r_i - r_j)^2 - 2 sigma^2 = 1 - 2, 0.25 - 2, 4 - 2 = -1, -1.75, 2
    # m = 4.75 / 3; scale_k = sqrt(4 (x_k^2 + m)) = 2.5246, 2.6407, 4.8963; x|x| = 0.01, -0.16, 4.41
    # scaled_square: ((1.01 / 2.5246)^2 + (1.59 / 2.6407)^2 + (2.41 / 4.8963)^2) / 3 = 0.25496
    # operator_square: the pair at x < 0 has its target floored at 0: (0.16 / 2.6407)^2 replaces the middle term
    d, d_next = torch.tensor([1.0, 0.5, 3.0]), torch.ones(3)
    r_i, r_j, s = torch.zeros(3), torch.tensor([1.0, 0.5, 2.0]), torch.ones(3)
    assert rap_loss(d, d_next, r_i, r_j, s, s, 0.9, form="scaled_square").item() == pytest.approx(
        0.25496, abs=1e-5
    )
    assert rap_loss(d, d_next, r_i, r_j, s, s, 0.9, form="operator_square").item() == pytest.approx(
        0.13533, abs=1e-5
    )


def test_rap_loss_where_the_mean_target_is_negative_only_operator_square_stays_at_d_ge_gamma_d_next():
    # one pair, two draws: r_i - r_j = 1 and 0, sigma_i = sigma_j = 1 -> targets -1 and -2, mean -1.5 (variances
    # larger than the rewards' noise); d_next = 0, so x = d. Both draws share x and so the scale: the
    # gradient is 2|x| sum_k (x|x| - t_k) / scale, 0 for scaled_square at x|x| = -1.5, x = -sqrt(1.5).
    # operator_square floors both targets at 0 there, so descent raises x; above 0 it lowers x back to 0.
    r_i, r_j, s = torch.tensor([1.0, 0.0]), torch.zeros(2), torch.ones(2)

    def slope(x, form):
        d = torch.full((2,), x, requires_grad=True)
        rap_loss(d, torch.zeros(2), r_i, r_j, s, s, 0.5, form=form).backward()
        return d.grad.sum().item()

    assert slope(-(1.5**0.5), "scaled_square") == pytest.approx(0.0, abs=1e-6)
    assert slope(-(1.5**0.5), "operator_square") < -0.1  # descent: x goes up
    assert slope(0.3, "operator_square") > 0.01  # descent: x goes down, to 0
    assert slope(0.3, "scaled_square") == pytest.approx(slope(0.3, "operator_square"))  # the same on x >= 0


@pytest.mark.parametrize(
    ("form", "minimiser", "other"),
    [("scaled_square", 1.0, 1.25**0.5), ("operator_square", 1.0, 1.25**0.5), ("root", 1.25**0.5, 1.0)],
)
def test_rap_loss_minimiser_over_reward_noise(form, minimiser, other):
    # one pair, two noise draws: r_i - r_j = 3 and 1, sigma_i = sigma_j = sqrt(2) -> targets 9 - 4 = 5 and
    # 1 - 4 = -3, mean 1 = (E r_i - E r_j)^2 - 1 (Eq. 11 with a noise variance of 1 in the difference).
    # d_next = 0, so x = d. The scaled square's minimiser is sqrt(mean target) = 1; the root's is the mean
    # of the clamped roots, (sqrt(5) + 0) / 2 = sqrt(1.25): d/dx at the other form's minimiser is not 0.
    r_i, r_j, s = torch.tensor([3.0, 1.0]), torch.zeros(2), torch.full((2,), 2.0**0.5)
    for x, zero in ((minimiser, True), (other, False)):
        d = torch.full((2,), x, requires_grad=True)
        rap_loss(d, torch.zeros(2), r_i, r_j, s, s, 0.5, form=form).backward()
        assert (abs(d.grad.sum().item()) < 1e-5) is zero


def test_rap_loss_gradient_flows_only_through_d():
    d = torch.tensor([3.0], requires_grad=True)
    d_next = torch.tensor([2.0], requires_grad=True)
    sigma = torch.tensor([0.5], requires_grad=True)
    loss = rap_loss(d, d_next, torch.tensor([1.0]), torch.tensor([-1.0]), sigma, sigma, 0.5)
    loss.backward()
    # d/dd of ((d - 1)^2 - 3.5)^2 at d = 3 is 2 * (4 - 3.5) * 2 * (3 - 1) = 4
    assert d.grad.item() == pytest.approx(4.0)
    assert d_next.grad is None and sigma.grad is None


def _objective_batch(n=4, features=3, action_dim=2):
    g = torch.Generator().manual_seed(1)
    z = torch.randn(n, features, generator=g, requires_grad=True)
    return MetricBatch(
        z=z,
        z_next=torch.randn(n, features, generator=g),
        z_target=torch.randn(n, features, generator=g),
        actions=torch.rand(n, action_dim, generator=g) * 2 - 1,
        rewards=torch.randn(n, 1, generator=g),
        dones=torch.zeros(n, 1),
        gamma=0.9,
    )


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"angle_weight": "auto"},
        {"reward_correction": False},
        {"learned_dynamics": False},
        {"next_state_distance": "w2", "huber": True, "angle_weight": 1e-6},
        {"next_state_encoder": "online"},
        {"next_state_encoder": "online", "next_state_distance": "w2"},
    ],
)
def test_rap_objective_matches_its_equations(monkeypatch, options):
    """The objective's total equals alpha_RAP * Eq. 15 + alpha_P * L_P + L_r recomputed from its heads."""
    perm = torch.tensor([2, 0, 3, 1])
    monkeypatch.setattr(rap_module, "random_pairs", lambda n, device: perm)
    objective = RAPObjective(3, 2, rap_coef=0.5, dynamics_coef=1e-4, reward_coef=1.0, hidden=8, **options)
    batch = _objective_batch()
    total, logs = objective(batch)

    # "auto": the first batch sets k = rms(r) / ((1 - gamma) pi / 2)
    auto_k = batch.rewards.pow(2).mean().sqrt() / ((1 - 0.9) * math.pi / 2)
    k = auto_k if options.get("angle_weight") == "auto" else options.get("angle_weight", 10.0)
    mu_r, s_r = objective.reward_head(batch.z)
    mu_p, s_p = objective.dynamics_head(batch.z, batch.actions)
    # the next-state term's prediction: from phi(s), or from phi_bar(s) with next_state_encoder="target"
    source = batch.z_target if options.get("next_state_encoder", "target") == "target" else batch.z
    mu_n, s_n = objective.dynamics_head(source, batch.actions)
    r = batch.rewards[:, 0]
    s = s_r[:, 0] if options.get("reward_correction", True) else torch.zeros(4)
    if not options.get("learned_dynamics", True):
        d_next = torch.stack([rap_distance(batch.z_next[i], batch.z_next[perm[i]], k) for i in range(4)])
    elif options.get("next_state_distance") == "w2":
        d_next = torch.stack(
            [per_dim_gaussian_w2(mu_n[i], s_n[i], mu_n[perm[i]], s_n[perm[i]]) for i in range(4)]
        )
    else:
        d_next = torch.stack([rap_distance(mu_n[i], mu_n[perm[i]], k) for i in range(4)])
    d = torch.stack([rap_distance(batch.z[i], batch.z[perm[i]], k) for i in range(4)])
    lhs = (d - 0.9 * d_next) ** 2
    target = (r - r[perm]) ** 2 - s**2 - s[perm] ** 2
    err = lhs - target
    expected_rap = (
        torch.where(err.abs() < 1, 0.5 * err**2, err.abs() - 0.5) if options.get("huber") else err**2
    ).mean()
    expected_reward = (0.5 * ((batch.rewards - mu_r) / s_r) ** 2 + torch.log(s_r)).mean()
    expected_dyn = (0.5 * ((batch.z_next - mu_p) / s_p) ** 2 + torch.log(s_p)).mean()

    assert logs["rap_loss"].item() == pytest.approx(expected_rap.item(), rel=1e-5)
    assert logs["reward_loss"].item() == pytest.approx(expected_reward.item(), rel=1e-5)
    assert logs["dynamics_loss"].item() == pytest.approx(expected_dyn.item(), rel=1e-5)
    expected_total = 0.5 * expected_rap + 1e-4 * expected_dyn + expected_reward
    assert total.item() == pytest.approx(expected_total.item(), rel=1e-5)


def test_auto_angle_weight_follows_the_running_reward_rms():
    """k = sqrt(running mean of r^2) / ((1 - gamma) pi / 2): the first batch sets it, later ones move it by
    1 - momentum; evaluation mode does not move it; before any batch asking for it is a clear error."""
    objective = RAPObjective(3, 2, hidden=8, angle_weight="auto")
    with pytest.raises(RuntimeError, match="train before measuring distances"):
        objective.eval().current_angle_weight()
    objective.train()
    batch = _objective_batch()
    batch.rewards = torch.full((4, 1), 2.0)  # mean r^2 = 4
    objective(batch)
    assert float(objective.current_angle_weight()) == pytest.approx(2.0 / (0.1 * math.pi / 2), rel=1e-6)
    batch.rewards = torch.full((4, 1), -4.0)  # mean r^2 = 16: 0.99 * 4 + 0.01 * 16 = 4.12
    objective(batch)
    assert float(objective.current_angle_weight()) == pytest.approx(4.12**0.5 / (0.1 * math.pi / 2), rel=1e-6)
    objective.eval()
    objective(batch)
    assert float(objective.current_angle_weight()) == pytest.approx(4.12**0.5 / (0.1 * math.pi / 2), rel=1e-6)
    with pytest.raises(ValueError, match="'auto'"):
        RAPObjective(3, 2, angle_weight="large")


def test_rap_objective_trains_encoder_output_and_heads():
    objective = RAPObjective(3, 2, hidden=8)
    batch = _objective_batch()
    total, _ = objective(batch)
    total.backward()
    assert batch.z.grad is not None and batch.z.grad.abs().sum() > 0
    for head in (objective.reward_head, objective.dynamics_head):
        assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in head.parameters())


def test_rap_objective_rejects_unknown_next_state_distance():
    with pytest.raises(ValueError, match="next_state_distance"):
        RAPObjective(3, 2, next_state_distance="l2")
    with pytest.raises(ValueError, match="next_state_encoder"):
        RAPObjective(3, 2, next_state_encoder="both")


@pytest.mark.parametrize("next_state_encoder", ["online", "target"])
def test_next_state_term_is_a_target_without_gradient(next_state_encoder):
    """With only the RAP term, the dynamics head (inside the target) gets no gradient, and the
    embedding only through d(z_i, z_j); the target variant reads phi_bar(s) and asks for it."""
    objective = RAPObjective(
        3, 2, hidden=8, dynamics_coef=0.0, reward_coef=0.0, next_state_encoder=next_state_encoder
    )
    assert objective.needs_target_embedding == (next_state_encoder == "target")
    assert not objective.distance_to_target
    batch = _objective_batch()
    total, _ = objective(batch)
    total.backward()
    assert all(
        p.grad is None or torch.count_nonzero(p.grad) == 0 for p in objective.dynamics_head.parameters()
    )
    assert torch.count_nonzero(batch.z.grad) > 0


def test_residual_dynamics_head_predicts_the_embedding_plus_a_change():
    from sb3_rap.nn.heads import DynamicsHead

    torch.manual_seed(0)
    head = DynamicsHead(4, 2, hidden=8, residual=True)
    z, a = torch.randn(3, 4), torch.rand(3, 2)
    mu, sigma = head(z, a)
    plain_mu, plain_sigma = DynamicsHead.__mro__[1].forward(head, torch.cat([z, a], -1))
    torch.testing.assert_close(mu, z + plain_mu)
    torch.testing.assert_close(sigma, plain_sigma)


def test_residual_dynamics_keeps_the_first_rap_targets_small():
    """At initialisation, embeddings of LayerNorm size (||z||^2 ~ n) against a dynamics head that
    predicts ~0 give (d - gamma d')^2 ~ (2n)^2; predicting "no change" gives ((1 - gamma) d)^2."""
    torch.manual_seed(0)
    n = 100
    z = torch.randn(64, n)
    batch = MetricBatch(
        z=z,
        z_next=z + 0.01 * torch.randn(64, n),
        z_target=z,
        actions=torch.zeros(64, 2),
        rewards=torch.rand(64, 1),
        dones=torch.zeros(64, 1),
        gamma=0.99,
    )
    losses = {}
    for residual in (False, True):
        torch.manual_seed(1)
        _, logs = RAPObjective(n, 2, residual_dynamics=residual)(batch)
        losses[residual] = logs["rap_loss"].item()
    assert losses[False] > 1e7  # ~ (2n)^4
    assert losses[True] < 1e-3 * losses[False]


def _terminal_batch(dones):
    """Three transitions with next embeddings (1, 0), (0, 2), (3, 4); pairs (0, 1), (1, 2), (2, 0)."""
    z_next = torch.tensor([[1.0, 0.0], [0.0, 2.0], [3.0, 4.0]])
    return MetricBatch(
        z=torch.zeros(3, 2),
        z_next=z_next,
        z_target=z_next.clone(),
        actions=torch.zeros(3, 1),
        rewards=torch.zeros(3, 1),
        dones=torch.tensor(dones).view(3, 1),
        gamma=0.9,
    )


def test_terminated_next_states_are_the_absorbing_state_at_the_origin():
    objective = RAPObjective(2, 1, hidden=4, learned_dynamics=False, angle_weight=10.0)
    j = torch.tensor([1, 2, 0])
    # 0 and 2 terminate: (0, 1) -> ||(0, 2)||^2 = 4; (1, 2) -> 4; (2, 0) two absorbing states -> 0
    d = objective._next_state_distance(_terminal_batch([1.0, 0.0, 1.0]), j, None, None)
    torch.testing.assert_close(d, torch.tensor([4.0, 4.0, 0.0]))
    # none terminates: Def. 5.4, e.g. (0, 1): 1 + 4 + 10 * pi / 2
    d = objective._next_state_distance(_terminal_batch([0.0, 0.0, 0.0]), j, None, None)
    torch.testing.assert_close(d[0], torch.tensor(5.0 + 10.0 * math.pi / 2))
    torch.testing.assert_close(
        d, rap_distance(_terminal_batch([0.0] * 3).z_next, _terminal_batch([0.0] * 3).z_next[j], 10.0)
    )


@pytest.mark.parametrize("next_state_distance", ["rap", "w2"])
def test_terminated_predictions_are_the_absorbing_state_too(next_state_distance):
    objective = RAPObjective(2, 1, hidden=4, next_state_distance=next_state_distance)
    batch, j = _terminal_batch([1.0, 0.0, 0.0]), torch.tensor([1, 2, 0])
    with torch.no_grad():
        mu, sigma = objective.dynamics_head(batch.z_target, batch.actions)
    d = objective._next_state_distance(batch, j, None, None)
    if next_state_distance == "w2":  # the point mass at 0: per-dimension sqrt(mu^2 + sigma^2)
        expected_0 = torch.sqrt(mu[1] ** 2 + sigma[1] ** 2).mean()
    else:
        expected_0 = (mu[1] ** 2).sum()
    torch.testing.assert_close(d[0], expected_0)
    torch.testing.assert_close(
        d[1], objective._next_state_distance(_terminal_batch([0.0] * 3), j, None, None)[1]
    )


def test_terminations_can_be_ignored():
    objective = RAPObjective(2, 1, hidden=4, learned_dynamics=False, absorbing_terminals=False)
    j = torch.tensor([1, 2, 0])
    d = objective._next_state_distance(_terminal_batch([1.0, 0.0, 1.0]), j, None, None)
    torch.testing.assert_close(d, objective._next_state_distance(_terminal_batch([0.0] * 3), j, None, None))


def test_reward_scale_std_divides_the_rap_target_rewards_by_their_running_std(monkeypatch):
    """reward_scale="std": Eq. 15 with r / std and sigma_r / std, std an exponential average of the
    batch variances (the first batch's to start, momentum 0.99), frozen in eval mode."""
    perm = torch.tensor([2, 0, 3, 1])
    monkeypatch.setattr(rap_module, "random_pairs", lambda n, device: perm)
    batch = _objective_batch()
    torch.manual_seed(0)
    plain = RAPObjective(3, 2, hidden=8, angle_weight=10.0)
    torch.manual_seed(0)
    scaled = RAPObjective(3, 2, hidden=8, angle_weight=10.0, reward_scale="std")
    _, logs = scaled(batch)
    var = batch.rewards.var()
    assert scaled.reward_var.item() == pytest.approx(var.item())
    # the same loss as the plain objective on rewards divided by the std, its reward std divided too
    _mu_r, s_r = plain.reward_head(batch.z)
    std = var.sqrt()
    d = plain.distance(batch.z, batch.z[perm])
    d_next = plain._next_state_distance(batch, perm, *plain.dynamics_head(batch.z, batch.actions))
    r, s = batch.rewards[:, 0] / std, s_r[:, 0] / std
    expected = rap_loss(d, d_next, r, r[perm], s, s[perm], batch.gamma)
    assert logs["rap_loss"].item() == pytest.approx(expected.item(), rel=1e-5)
    second = _objective_batch()
    second.rewards.mul_(3.0)
    scaled(second)
    assert scaled.reward_var.item() == pytest.approx(0.99 * var.item() + 0.01 * 9.0 * var.item(), rel=1e-5)
    scaled.eval()
    scaled(second)
    assert scaled.reward_var.item() == pytest.approx(0.99 * var.item() + 0.01 * 9.0 * var.item(), rel=1e-5)
    with pytest.raises(ValueError, match="reward_scale"):
        RAPObjective(3, 2, reward_scale="max")


def _random_batch(z):
    """Random transitions around the embeddings ``z``, 2-d actions, none terminated."""
    n, dim = z.shape
    return MetricBatch(
        z=z,
        z_next=torch.randn(n, dim),
        z_target=torch.randn(n, dim),
        actions=torch.randn(n, 2),
        rewards=torch.randn(n, 1),
        dones=torch.zeros(n, 1),
        gamma=0.99,
    )


@pytest.mark.parametrize("heads_train_encoder", [True, False])
def test_heads_reach_the_encoder_only_when_heads_train_encoder(heads_train_encoder):
    # with rap_coef=0 the objective is the two NLLs: their gradient reaches z only when the heads train the
    # encoder (the released code); Algorithm 1's steps 6-7 train the heads alone. The heads learn either way.
    torch.manual_seed(0)
    objective = RAPObjective(4, 2, rap_coef=0.0, heads_train_encoder=heads_train_encoder)
    z = torch.randn(8, 4, requires_grad=True)
    loss, _ = objective(_random_batch(z))
    loss.backward()
    assert (z.grad is not None and z.grad.abs().sum() > 0) == heads_train_encoder
    for head in (objective.reward_head, objective.dynamics_head):
        assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in head.parameters() if p.dim() > 1)


def test_without_the_heads_on_the_encoder_the_rap_loss_still_reaches_it():
    torch.manual_seed(0)
    objective = RAPObjective(4, 2, heads_train_encoder=False, angle_weight=10.0)
    z = torch.randn(8, 4, requires_grad=True)
    loss, _ = objective(_random_batch(z))
    loss.backward()
    assert z.grad is not None and z.grad.abs().sum() > 0
