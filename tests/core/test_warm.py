"""Compiled kernels and time limits: a solve keeps its limit with a cold numba cache (the kernels are
loaded before the clock starts), and ``python -m framework.warm`` (run by ``make setup``) fills the cache."""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT, run_cli

W100 = ROOT / "conf" / "instances" / "w100_c5_cap10.json"


@pytest.mark.campaign
def test_a_route_solve_keeps_its_time_limit_with_a_cold_numba_cache(tmp_path):
    cache = tmp_path / "empty-numba-cache"
    cache.mkdir()
    result = run_cli(
        "experiment=route",
        f"instance={W100}",
        "task_planner=hybrid",
        "time_limit=1",
        f"hydra.run.dir={tmp_path}/run",
        cwd=tmp_path,
        env={"NUMBA_CACHE_DIR": str(cache)},
    )
    assert result.returncode == 0, result
    seconds = json.loads((tmp_path / "run" / "timings.json").read_text())["seconds"]
    assert seconds < 1.5, f"the 1 s solve took {seconds:.2f} s with a cold cache (compiling on the clock)"
    assert any(cache.rglob("dp._fill-*.nbi")), "the kernels were not compiled into this cache"


@pytest.mark.campaign
def test_warm_fills_an_empty_numba_cache(tmp_path):
    cache = tmp_path / "empty-numba-cache"
    cache.mkdir()
    script = (
        "import framework.warm as w; w.WARM_RUNS = w.WARM_RUNS[:1]; "  # the routing entry only (time)
        "import sys; sys.exit(w.main())"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "NUMBA_CACHE_DIR": str(cache)},
    )
    assert done.returncode == 0, done.stderr
    assert "warming routing DP and local search" in done.stdout and "skipped" not in done.stdout, done.stdout
    names = {p.name.split("-")[0] for p in cache.rglob("*.nbi")}
    assert {"dp._fill", "local_search.split_cost", "local_search._descend_some"} <= names, names


def test_every_warm_run_names_an_experiment_that_exists():
    from framework.warm import WARM_RUNS

    for what, overrides in WARM_RUNS:
        experiment = next(o.split("=", 1)[1] for o in overrides if o.startswith("experiment="))
        assert (ROOT / "conf" / "experiment" / f"{experiment}.yaml").is_file(), what
