"""Every algorithm of the comparison trains a few hundred steps on a real pixel dm_control task and
on a state-based task: its losses stay finite and every network it trains moves."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from peers_helpers import (
    ALGOS,
    make_pendulum,
    make_pixel_cartpole,
    tiny_kwargs,
)


def _snapshot(model) -> dict[str, list[torch.Tensor]]:
    groups = {
        "encoder": model.policy.encoder.parameters(),
        "encoder_target": model.policy.encoder_target.parameters(),
        "q_heads": model._q_head_parameters(model.critic),
        "q_target_heads": model._q_head_parameters(model.critic_target),
        "actor": [p for n, p in model.actor.named_parameters() if not n.startswith("features_extractor.")],
        "log_ent_coef": [model.log_ent_coef],
    }
    if model.objective is not None and len(list(model.objective.parameters())) > 0:
        groups["objective"] = model.objective.parameters()
    return {name: [p.detach().clone() for p in params] for name, params in groups.items()}


def _train_and_check(model, steps: int) -> None:
    before = _snapshot(model)
    model.learn(steps)
    model.train(gradient_steps=5, batch_size=model.batch_size)  # fresh logs of the trained model
    logged = model.logger.name_to_value
    losses = {k: v for k, v in logged.items() if k.startswith("train/") and k.endswith("loss")}
    assert "train/critic_loss" in losses and "train/actor_loss" in losses
    for key, value in losses.items():
        assert np.isfinite(value), key
    after = _snapshot(model)
    assert after.keys() == before.keys()
    for name in before:
        assert before[name], name
        moved = any(not torch.equal(a, b) for a, b in zip(before[name], after[name]))
        assert moved, f"{name} did not move"
        assert all(torch.isfinite(p).all() for p in after[name]), name


@pytest.mark.slow
@pytest.mark.parametrize("algo", ALGOS)
def test_trains_on_pixel_cartpole(algo):
    model = algo("CnnPolicy", make_pixel_cartpole(size=32), **tiny_kwargs(algo))
    _train_and_check(model, 300)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ALGOS)
def test_trains_on_pendulum(algo):
    model = algo("MlpPolicy", make_pendulum(), **tiny_kwargs(algo, pixels=False))
    _train_and_check(model, 300)
