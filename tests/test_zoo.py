"""zoo_configs (Table 2 / Table 3 values, every key checked) and the real rl_zoo3 train and enjoy."""

from __future__ import annotations

import numpy as np
import pytest

import sb3_rap.envs
from sb3_rap import RAPSAC
from sb3_rap.algos.registry import ALGORITHMS, DEFAULT_CONF_DIR
from sb3_rap.experiments.config import ConfigError, check_file, config_path
from sb3_rap.experiments.zoo_files import OWN, render
from sb3_rap.zoo import enjoy_argv, main, parse_kwargs, register_algos, train_argv

DMC_TASK = "DMC-cartpole-swingup-natural-v0"
# Table 3 (and App. C.2 for CARLA)
ACTION_REPEATS = {"cartpole-swingup": 8, "cheetah-run": 4, "finger-spin": 2, "walker-walk": 2}
# Table 2 per domain (the 2D highway takes the CARLA column, with App. D.2's 500K steps):
# learning rate, replay capacity, actor and target update interval, agent steps
DOMAINS = {
    "DMC": (5e-4, 1_000_000, 2, 1_000_000),
    "Robosuite": (1e-3, 100_000, 1, 500_000),
    "CARLA": (1e-3, 100_000, 2, 100_000),
    "Highway": (1e-3, 100_000, 2, 500_000),
    "PixelPendulum": (5e-4, 1_000_000, 2, 100_000),  # not a paper task: the DMC column, 100K steps
}
SHARED = dict(
    batch_size=128, gamma=0.99, tau=0.01, encoder_tau=0.05, ent_coef_learning_rate=1e-4, policy="CnnPolicy"
)
TINY = [
    "learning_starts:50",
    "buffer_size:1000",
    "batch_size:16",
    "policy_kwargs:dict(net_arch=[32, 32], features_extractor_kwargs=dict(features_dim=16, channels=8))",
]


@pytest.fixture(scope="module")
def configs():
    return {algo: check_file(config_path(algo)) for algo in ALGORITHMS}


@pytest.mark.parametrize("algo", list(OWN))
def test_config_files_are_in_sync_with_their_one_source(algo):
    rewrite = "rewrite them: python -m sb3_rap.experiments.zoo_files"
    assert config_path(algo).read_text() == render(algo), rewrite


def test_every_algorithm_has_a_checked_config_for_every_env(configs):
    ids = set(sb3_rap.envs.env_ids()) - {"DMC-v0"}  # DMC-v0 needs a domain and task of the user's
    for algo, sections in configs.items():
        assert set(sections) == ids, algo
        assert "<<: *dmc" in config_path(algo).read_text()  # the domains share one template


@pytest.mark.parametrize("algo", list(ALGORITHMS))
def test_configs_hold_table_2_and_table_3(configs, algo):
    for env_id, section in configs[algo].items():
        domain = next(d for d in DOMAINS if env_id.lower().startswith(d.lower()))
        lr, capacity, interval, steps = DOMAINS[domain]
        column = {
            "learning_rate": lr,
            "buffer_size": capacity,
            "actor_update_interval": interval,
            "target_update_interval": interval,
            "n_timesteps": steps,
        }
        for key, value in {**SHARED, **column}.items():
            assert section[key] == value, (algo, env_id, key)
        encoder = section["policy_kwargs"]["features_extractor_kwargs"]
        if domain == "CARLA":
            assert encoder == dict(features_dim=100, kernels=[5, 3, 3, 3], channels=64, strides=[2, 2, 2, 2])
            assert section["env_kwargs"] == {"action_repeat": 8}
        else:
            assert encoder == dict(features_dim=100, kernels=[3, 3, 3, 3], channels=32, strides=[2, 1, 1, 1])
        assert section["policy_kwargs"]["net_arch"] == [1024, 1024]
        if domain == "DMC":
            task = "-".join(env_id.split("-")[1:3])
            assert section["env_kwargs"] == {"action_repeat": ACTION_REPEATS[task]}
    if algo == "rapsac":
        # alpha_RAP is the preset's (0.1 in the default's joint update, Table 2's 0.5 in the others)
        assert "rap_coef" not in configs[algo][DMC_TASK] and configs[algo][DMC_TASK]["dynamics_coef"] == 1e-4


def test_only_an_algorithms_own_options_are_in_its_file(configs):
    own = {
        "rapsac": {"preset", "dynamics_coef"},
        "micosac": {"mico_weight", "beta"},
        "dbcsac": {"bisim_coef", "dynamics_coef", "reward_coef"},
        "drqsac": {"image_pad", "n_augmentations"},
        "pixelsac": set(),
    }
    common = set(SHARED) | {
        "learning_rate",
        "buffer_size",
        "actor_update_interval",
        "target_update_interval",
        "n_timesteps",
        "policy_kwargs",
        "env_kwargs",
    }
    for algo, sections in configs.items():
        assert set().union(*map(set, sections.values())) - common == own[algo]


def test_algorithms_are_registered_where_rl_zoo3_reads_them():
    import rl_zoo3
    import rl_zoo3.enjoy
    import rl_zoo3.exp_manager
    import rl_zoo3.train

    register_algos()
    for module in (rl_zoo3, rl_zoo3.train, rl_zoo3.exp_manager, rl_zoo3.enjoy):
        assert module.ALGOS["rapsac"] is RAPSAC and set(ALGORITHMS) <= set(module.ALGOS)


def test_train_command_line_merges_env_kwargs_and_evaluates_on_the_eval_split():
    argv = train_argv(
        [
            "--algo",
            "rapsac",
            "--env",
            "DMC-cheetah-run-natural-v0",
            "--env-kwargs",
            "image_size:32",
            "fast_render:True",
            "-n",
            "10",
        ]
    )
    assert argv[:2] == ["-n", "10"]
    assert argv[argv.index("--conf-file") + 1] == str(DEFAULT_CONF_DIR / "rapsac.yml")
    env_at, eval_at = argv.index("--env-kwargs"), argv.index("--eval-env-kwargs")
    # the config's action repeat survives the command line's kwargs (rl_zoo3 alone would replace them)
    assert parse_kwargs(argv[env_at + 1 : eval_at], "") == {
        "action_repeat": 4,
        "image_size": 32,
        "fast_render": True,
    }
    assert parse_kwargs(argv[eval_at + 1 : argv.index("--gym-packages")], "") == {
        "action_repeat": 4,
        "image_size": 32,
        "fast_render": True,
        "split": "eval",
    }
    assert argv[-2:] == ["--gym-packages", "sb3_rap.envs"]

    enjoy = enjoy_argv(["--algo", "rapsac", "--env", DMC_TASK, "--env-kwargs", "image_size:32"])
    assert enjoy[enjoy.index("--env-kwargs") + 1] == "split:'eval'" and "--no-render" in enjoy


def test_bad_zoo_input_fails_before_rl_zoo3_runs(tmp_path):
    with pytest.raises(ValueError, match=r"--eval-env-kwargs 'split:eval'.*quotes"):
        train_argv(["--algo", "rapsac", "--env", DMC_TASK, "--eval-env-kwargs", "split:eval"])
    with pytest.raises(ConfigError, match=r"--env-kwargs: unknown key 'image_sise'.*'image_size'"):
        train_argv(["--algo", "rapsac", "--env", DMC_TASK, "--env-kwargs", "image_sise:32"])
    conf = tmp_path / "my_rapsac.yml"
    conf.write_text(f"{DMC_TASK}:\n  batch_size: 12.5\n")
    # a message, no traceback
    with pytest.raises(SystemExit, match=rf"my_rapsac.yml: {DMC_TASK}: 'batch_size' must be int"):
        main(["train", "--algo", "rapsac", "--env", DMC_TASK, "--conf-file", str(conf)])


def _run_zoo(capsys, *argv: str) -> str:
    main(list(argv))
    return capsys.readouterr().out


def _zoo_train(capsys, algo: str, env_id: str, options: str, *hyperparams: str) -> str:
    """rl_zoo3 train into ./logs with seed 0, one thread, tiny networks and ``hyperparams``."""
    common = f"train --algo {algo} --env {env_id} --seed 0 --num-threads 1 -f logs {options}".split()
    return _run_zoo(capsys, *common, "--hyperparams", *TINY, *hyperparams)


@pytest.mark.slow
def test_rl_zoo3_trains_evaluates_saves_and_enjoys_a_dmc_pixel_agent(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    options = "-n 200 --eval-freq 100 --eval-episodes 1 --env-kwargs image_size:32 fast_render:True"
    out = _zoo_train(capsys, "rapsac", DMC_TASK, options, "head_hidden:32")
    run = tmp_path / "logs" / "rapsac" / f"{DMC_TASK}_1"
    expected = "{'action_repeat': 8, 'image_size': 32, 'fast_render': True, 'split': 'eval'}"
    assert f"eval_env_kwargs={expected}" in out
    assert "Stacking" not in out and "VecTransposeImage" not in out and "Normaliz" not in out
    evaluations = np.load(run / "evaluations.npz")
    assert list(evaluations["timesteps"]) == [100, 200]
    model = RAPSAC.load(run / f"{DMC_TASK}.zip", custom_objects={"buffer_size": 1})
    assert model.observation_space.shape == (9, 32, 32)  # the env's own frame stack, not stacked again
    assert model.num_timesteps == 200 and (run / "best_model.zip").is_file()
    args = (run / DMC_TASK / "args.yml").read_text()  # rl_zoo3's record of the command line
    assert "eval_env_kwargs" in args and "split: eval" in args

    out = _run_zoo(capsys, *f"enjoy --algo rapsac --env {DMC_TASK} -f logs -n 130 --num-threads 1".split())
    assert "1 Episodes" in out and "Mean reward:" in out


@pytest.mark.slow
@pytest.mark.parametrize(
    "algo, env_id", [("pixelsac", "Highway-pixels-v0"), ("drqsac", "Robosuite-Door-distracted-v0")]
)
def test_rl_zoo3_trains_robosuite_and_highway_agents_with_their_configs(
    tmp_path, capsys, monkeypatch, algo, env_id
):
    monkeypatch.chdir(tmp_path)
    _zoo_train(capsys, algo, env_id, "-n 40 --eval-freq -1 --env-kwargs image_size:32", "learning_starts:20")
    model = ALGORITHMS[algo].cls.load(
        tmp_path / "logs" / algo / f"{env_id}_1" / f"{env_id}.zip", custom_objects={"buffer_size": 1}
    )
    assert model.num_timesteps == 40 and model.observation_space.shape == (9, 32, 32)
    interval = 1 if env_id.startswith("Robosuite") else 2
    assert (model.lr_schedule(1.0), model.actor_update_interval, model.target_update_interval) == (
        1e-3,
        interval,
        interval,
    )
