"""One registration makes an algorithm known to the command line, the configs, rl_zoo3 and the reports."""

from __future__ import annotations

from typing import Any, ClassVar

import pytest
import yaml

import sb3_rap.envs  # noqa: F401  (registers the env ids)
from sb3_rap.algos.metric_sac import MetricSAC
from sb3_rap.algos.registry import ALGORITHMS, register
from sb3_rap.cli import build_parser, main
from sb3_rap.objectives.base import AuxiliaryObjective, MetricBatch
from sb3_rap.validation import Real, Rule, check_call
from sb3_rap.zoo import register_algos, train_argv

TASK = "DMC-cartpole-swingup-natural-v0"  # action repeat 8: one episode is 125 agent steps


class ToyObjective(AuxiliaryObjective):
    """``toy_weight * mean ||phi(s)||^2``: a loss of the encoder alone, no heads."""

    def __init__(self, toy_weight: float) -> None:
        super().__init__()
        self.toy_weight = toy_weight

    def forward(self, batch: MetricBatch):
        loss = batch.z.float().pow(2).mean()
        return self.toy_weight * loss, {"toy_loss": loss.detach()}


class ToySAC(MetricSAC):
    """MetricSAC with the toy objective.

    :param toy_weight: weight of the toy loss
    """

    argument_rules: ClassVar[dict[str, Rule]] = {"toy_weight": Real(0.0)}

    def __init__(
        self, policy: Any, env: Any, toy_weight: float = 0.1, _init_setup_model: bool = True, **kwargs: Any
    ) -> None:
        check_call(ToySAC, self, locals())
        super().__init__(policy, env, _init_setup_model=False, **kwargs)
        self.toy_weight = toy_weight
        if _init_setup_model:
            self._setup_model()

    def _make_objective(self) -> ToyObjective:
        return ToyObjective(self.toy_weight)


@pytest.fixture
def toy(tmp_path):
    """ToySAC registered as ``toysac`` with a tiny config of its own, unregistered after the test."""
    config = tmp_path / "toysac.yml"
    config.write_text(yaml.safe_dump({TASK: {"n_timesteps": 100, "policy": "CnnPolicy", "toy_weight": 0.2}}))
    entry = register("toysac", "Toy", ToySAC, config)
    yield entry
    del ALGORITHMS["toysac"]


def test_a_registered_objective_reaches_the_cli_the_zoo_and_the_report(toy, tmp_path, capsys):
    # command line: named in the help, its config checked and run, its runs reported under its paper name
    run_help = build_parser()._subparsers._group_actions[0].choices["run"].format_help()
    assert "toysac" in run_help
    main(["check-config", str(toy.config)])
    assert "1 sections ok" in capsys.readouterr().out
    out = tmp_path / "results"
    tiny = [
        "batch_size=16",
        "buffer_size=1000",
        "learning_starts=50",
        "env_kwargs={image_size: 32, fast_render: true}",
        "policy_kwargs={net_arch: [32, 32], features_extractor_kwargs: {features_dim: 16, channels: 8}}",
    ]
    main(
        [
            "run",
            "--methods",
            "toysac,pixelsac",
            "--tasks",
            TASK,
            "--out",
            str(out),
            "--eval-freq",
            "100",
            "--eval-episodes",
            "1",
            "--timesteps",
            "100",
            "--no-progress-bar",
            *(f"--set={s}" for s in tiny),
        ]
    )
    main(["report", str(out), "--reps", "10"])
    table = (out / "report" / "table.md").read_text()
    assert table.index("| SAC") < table.index("| Toy")  # after the package's own, in registration order
    # rl_zoo3: the class in its ALGOS, the registered config as the default --conf-file
    import rl_zoo3

    register_algos()
    assert rl_zoo3.ALGOS["toysac"] is ToySAC
    argv = train_argv(["--algo", "toysac", "--env", TASK])
    assert argv[argv.index("--conf-file") + 1] == str(toy.config)


def test_registering_a_name_twice_or_a_misnamed_config_is_refused(tmp_path):
    with pytest.raises(ValueError, match="'rapsac' is registered already"):
        register("rapsac", "RAP", ToySAC)
    with pytest.raises(ValueError, match="must be named toysac.yml"):
        register("toysac", "Toy", ToySAC, tmp_path / "toy.yml")
    assert "toysac" not in ALGORITHMS
