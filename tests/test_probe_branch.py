"""The branch probe of the learning benchmark (`benchmarks/probe_branch.py`): one checkpointed state,
continued under each setting; branches with the same setting and seed are the same run, and a rerun
trains nothing again."""

import pytest


@pytest.fixture
def probe(benchmark_module):
    return benchmark_module("probe_branch")


def test_a_branch_spec_names_its_settings(probe):
    assert probe.parse_branch("off:rap_coef=0,reward_coef=0.5") == (
        "off",
        {"rap_coef": 0, "reward_coef": 0.5},
    )
    assert probe.parse_branch("same:") == ("same", {})
    with pytest.raises(SystemExit, match="name:key=value"):
        probe.parse_branch("rap_coef=0")


def test_branches_continue_one_state_and_a_rerun_trains_nothing(probe, tmp_path):
    job = dict(
        task="Pendulum-v1",
        method="rapsac",
        seed=3,
        branch_at=60,
        steps=80,
        eval_freq=10,
        episodes=1,
        branches=[("a", {}), ("b", {}), ("off", {"rap_coef": 0})],
        repeats=1,
        kwargs=dict(learning_rate=1e-3, learning_starts=40, batch_size=16, policy_kwargs=dict(net_arch=[16])),
        env_kwargs={},
        eval_env_kwargs={},
        folder=str(tmp_path / "seed3"),
    )
    results = {r["branch"]: r for r in probe.run_seed(job)}
    assert [p["step"] for p in results["a"]["curve"]] == [70, 80]
    # the same state, setting and seed: the same run, so settings are what branches differ by
    assert results["a"]["curve"] == results["b"]["curve"]
    assert results["off"]["settings"] == {"rap_coef": 0}
    assert results["off"]["curve"] != results["a"]["curve"]
    trunk_written = (tmp_path / "seed3" / "trunk.json").stat().st_mtime_ns
    assert probe.run_seed(job) == []
    assert (tmp_path / "seed3" / "trunk.json").stat().st_mtime_ns == trunk_written
    lines = probe.report(tmp_path, ["a", "off"])
    assert lines[2].startswith("| 3 | ") and "D (b - a) over 1 seeds: 0.0" in "\n".join(lines)
    assert (tmp_path / "branches.png").is_file()


def test_a_setting_no_part_of_the_model_has_is_refused(probe):
    from sb3_rap import RAPSAC

    model = RAPSAC("MlpPolicy", "Pendulum-v1", learning_starts=10, policy_kwargs=dict(net_arch=[8]))
    probe.apply_settings(model, {"rap_coef": 0.0})
    assert model.objective.rap_coef == 0.0 and model.rap_coef == 0.0
    with pytest.raises(SystemExit, match="'rap_coeff' is neither"):
        probe.apply_settings(model, {"rap_coeff": 0.0})


def _runs(name, *finals):
    return [{"branch": name, "repeat": i + 1, "final": f} for i, f in enumerate(finals)]


def test_d_is_each_settings_mean_final_minus_the_baselines_over_complete_seeds(probe):
    """By hand: seed 1 has rap (-150, -140) and off (-130, -136): D = -133 - (-145) = 12, floors 10 and 6;
    seed 2 has rap (-160, -160), off (-170, -166): D = -168 + 160 = -8, floors 0 and 4; seed 3 lacks a repeat."""
    seeds = {
        1: ({}, {"rap": _runs("rap", -150, -140), "off": _runs("off", -130, -136)}),
        2: ({}, {"rap": _runs("rap", -160, -160), "off": _runs("off", -170, -166)}),
        3: ({}, {"rap": _runs("rap", -150), "off": _runs("off", -120, -121)}),
    }
    d, floor = probe.differences(seeds, ["rap", "off"], repeats=2)
    assert d == {"off": [pytest.approx(12.0), pytest.approx(-8.0)]}
    assert floor == [pytest.approx(v) for v in (10.0, 6.0, 0.0, 4.0)]
