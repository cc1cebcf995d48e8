# The two commands a newcomer types: `make run` and `make test`. Both go through `setup`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
TORCH_PIN := torch==2.13.0
STAMP := $(VENV)/.setup-done

.PHONY: setup run test test-fast test-campaign lint bench ray-setup ray-test cluster-test clean

setup: $(STAMP)

$(STAMP): pyproject.toml examples/embodied-hello/pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	@# torch first and pinned: 2.13.0 is the local CPU wheel; an unpinned torch pulls a multi-GB CUDA build.
	$(PIP) install -q $(TORCH_PIN)
	$(PIP) install -q -e '.[dev,bench,mlflow]'
	$(PIP) install -q -e examples/embodied-hello
	@$(MAKE) --no-print-directory minizinc
	@$(MAKE) --no-print-directory chromium
	@# numba compiles its kernels on first use: fill its cache now, not inside the first run's budget.
	$(PY) -m framework.warm
	@touch $(STAMP)

.PHONY: minizinc
minizinc:
	@if command -v minizinc >/dev/null 2>&1; then \
	  true; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing the minizinc Debian package"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq minizinc >/dev/null; \
	else \
	  echo "MiniZinc is missing: run 'sudo apt-get install minizinc' (the CP-SAT planners work without it)"; \
	fi

# The report tests render report.html in Debian's headless Chromium (tests/report/); they skip without it.
.PHONY: chromium
chromium:
	@if command -v chromium >/dev/null 2>&1; then \
	  true; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing the chromium Debian package"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	else \
	  echo "Chromium is missing: run 'sudo apt-get install chromium' (the report tests skip without it)"; \
	fi

# report=true: the run ends by writing report.html into its folder and printing its path.
run: setup
	$(VENV)/bin/embodied experiment=waste_collection report=true

# Two workers (pytest-xdist): most tests run the `embodied` command in a subprocess.
test: setup
	$(PY) -m pytest -q -n 2 -m "not ray and not campaign" --durations=25

# The campaigns: kills at many moments, fuzzed run folders, lock races, cold numba caches, the metrics walk, the
# README commands, the longest guide runs and the resume tests (about 9 min).
test-campaign: setup
	$(PY) -m pytest -q -n 2 -m campaign

# Lint: ruff (lint and format check, configured in pyproject.toml) and the import layers (lint-imports).
lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/lint-imports --no-cache

# The fast lane: everything but the end-to-end runs marked slow.
test-fast: setup
	$(PY) -m pytest -q -n 2 -m "not ray and not slow and not campaign"

bench: setup
	$(PY) bench/world.py
	$(PY) bench/routing.py
	$(PY) bench/learning.py
	$(PY) bench/planning.py
	$(PY) bench/localization.py

# Ray (~400 MB) gets an environment of its own, so that `make setup` stays without it; pip resolves
# joblib 1.5 there (Hydra's Ray launcher wants cloudpickle < 3, joblib >= 1.6 wants >= 3): README, "On a cluster".
RAY_VENV := .venv-ray
RAY_STAMP := $(RAY_VENV)/.setup-done
ray-setup: $(RAY_STAMP)
$(RAY_STAMP): pyproject.toml examples/embodied-hello/pyproject.toml
	@test -x $(RAY_VENV)/bin/python || $(PYTHON) -m venv $(RAY_VENV)
	$(RAY_VENV)/bin/pip install -q --upgrade pip
	$(RAY_VENV)/bin/pip install -q $(TORCH_PIN)
	$(RAY_VENV)/bin/pip install -q -e '.[dev,ray]'
	$(RAY_VENV)/bin/pip install -q -e examples/embodied-hello
	$(RAY_VENV)/bin/python -m framework.warm
	@touch $(RAY_STAMP)

ray-test: ray-setup
	$(RAY_VENV)/bin/python -m pytest -q -m ray tests/core/test_ray_launcher.py tests/core/test_workers.py

# A two-node Ray cluster on this machine (tests/cluster/): one experiment's runs and a sweep's jobs on
# both nodes, the second node killed mid-run; stopped with all its processes, also when a step fails.
cluster-test: ray-setup
	$(RAY_VENV)/bin/python -m pytest -q -s -p no:cacheprovider -m ray tests/cluster

clean:
	rm -rf $(VENV) $(RAY_VENV) outputs/runs outputs/sweeps
