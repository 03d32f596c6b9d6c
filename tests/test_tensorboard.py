"""Tensorboard runs are named after the algorithm, as SB3's own algorithms name theirs."""

from __future__ import annotations

import pytest

from conftest import TINY_CNN_KWARGS, TinyImageEnv
from sb3_rap import RAPSAC, PixelSAC


@pytest.mark.parametrize("algo", [RAPSAC, PixelSAC])
def test_tensorboard_runs_are_named_after_the_algorithm(tmp_path, algo):
    kwargs = dict(learning_starts=4, batch_size=4, buffer_size=50, policy_kwargs=TINY_CNN_KWARGS)
    model = algo("CnnPolicy", TinyImageEnv(), tensorboard_log=str(tmp_path), device="cpu", **kwargs)
    model.learn(6)
    model.learn(6, tb_log_name="mine")
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{algo.__name__}_1", "mine_1"]
