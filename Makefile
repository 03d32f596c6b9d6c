# sb3-rap: `make demo` trains RAPSAC on a distracted DMC task, `make test` runs the quality gate
# (`make lint`) and then the tests.
# Both depend on an idempotent `make install` into .venv (CPU torch first, then the pinned rest).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.install-stamp
export MUJOCO_GL ?= egl
PYTEST_ARGS ?= -m "slow or not slow"

.PHONY: install demo lint test test-fast bench bench-learning clean

install: $(STAMP)

$(STAMP): setup.cfg pyproject.toml constraints.txt
	@command -v ldconfig >/dev/null && ldconfig -p | grep -q 'libEGL.so.1' || \
	  (echo "installing the system EGL/Mesa libraries for headless MuJoCo"; \
	   apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 >/dev/null)
	test -d $(VENV) || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -c constraints.txt torch==2.13.0 -e ".[all,dev]"
	$(BIN)/python -c "import torch, sys; v = torch.__version__; print('torch', v); sys.exit(0 if v.startswith('2.13.0') and not torch.version.cuda else 'torch was replaced: ' + v)"
	touch $(STAMP)

demo: install
	$(BIN)/python -m sb3_rap.cli demo

# The quality gate (settings in pyproject.toml): ruff's lint rules and formatting, mypy on the package.
# `make test` (what CI runs) runs it before the tests; test-fast, the quick loop, runs the tests alone.
lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy sb3_rap

test: install lint
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: install
	$(BIN)/python -m pytest -m "not slow"

bench: install
	$(BIN)/python benchmarks/bench_update.py
	$(BIN)/python benchmarks/bench_algos.py
	$(BIN)/python benchmarks/bench_buffer.py
	$(BIN)/python benchmarks/bench_envs.py
	$(BIN)/python benchmarks/bench_two_gradients.py
	$(BIN)/python benchmarks/bench_learn.py

# Learning benchmark (docs/learning.md): state tasks x methods x 5 seeds, then a report; resumable.
bench-learning: install
	$(BIN)/python benchmarks/bench_learning.py state --out results/bench_learning/state
	$(BIN)/python benchmarks/bench_learning.py pixels --out results/bench_learning/pixels_tied --seeds 0 1 2
	$(BIN)/python benchmarks/bench_learning.py pixels --out results/bench_learning/distractor \
	  --tasks PixelPendulum-natural-distractor-v0 --methods pixelsac rapsac

clean:
	rm -rf $(VENV) *.egg-info
