"""The built wheel works outside the checkout: its configs are package data, and the installed
``sb3-rap`` checks them and trains a short run."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"dbcsac.yml", "drqsac.yml", "micosac.yml", "pixelsac.yml", "rapsac.yml"}


def run(*command, cwd: Path) -> str:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    env.pop("PYTHONPATH", None)
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, f"{command}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


@pytest.mark.slow
def test_the_wheel_installed_in_a_fresh_venv_checks_its_configs_and_trains(tmp_path):
    source = tmp_path / "source"  # only what the build reads: no zoo_configs/ beside the package
    shutil.copytree(ROOT / "sb3_rap", source / "sb3_rap", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("setup.cfg", "pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    dist = tmp_path / "dist"
    run(*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(dist), str(source), cwd=tmp_path)
    (wheel,) = dist.glob("sb3_rap-*.whl")

    prefix = tmp_path / "venv"
    venv.create(prefix, with_pip=False)
    python = prefix / "bin" / "python"
    run(*pip, "--python", str(python), "install", "--no-deps", str(wheel), cwd=tmp_path)
    # the dependencies: this venv's packages, after the fresh venv's own (so sb3_rap is the wheel's)
    site = run(str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=tmp_path)
    (Path(site.strip()) / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    code = "import sb3_rap.algos.registry as c; print(c.__file__); print(c.DEFAULT_CONF_DIR)"
    where = run(str(python), "-c", code, cwd=tmp_path).split()
    assert all(Path(path).is_relative_to(prefix) for path in where), where
    configs = sorted(Path(where[1]).glob("*.yml"))
    assert {path.name for path in configs} == CONFIGS
    sb3_rap = str(prefix / "bin" / "sb3-rap")
    assert run(sb3_rap, "check-config", *map(str, configs), cwd=tmp_path).count("sections ok") == len(CONFIGS)

    tiny = {
        "env_kwargs": "{image_size: 32, fast_render: true}",
        "buffer_size": 100,
        "batch_size": 8,
        "learning_starts": 25,
        "policy_kwargs": "{net_arch: [16, 16], features_extractor_kwargs: {features_dim: 8, channels: 4}}",
    }
    grid = ["--methods", "pixelsac", "--tasks", "DMC-cartpole-swingup-none-v0", "--timesteps", "50"]
    grid += [arg for key, value in tiny.items() for arg in ("--set", f"{key}={value}")]
    options = ["--eval-freq", "50", "--eval-episodes", "1", "--threads", "1", "--no-progress-bar"]
    run(sb3_rap, "run", *grid, *options, "--out", "out", cwd=tmp_path)
    index = pd.read_csv(tmp_path / "out" / "index.csv")
    assert index[["status", "agent_steps"]].values.tolist() == [["done", 50]]
