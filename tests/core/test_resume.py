"""`embodied resume` continues what was started: with its own config, its checkpoints, its signals and exit code."""

import os
import signal
import subprocess
import sys
import time

import pytest
from omegaconf import OmegaConf

from tests.conftest import FIXTURE_PLUGINS, ROOT, read_json

TOY = [f"plugins.paths=[{FIXTURE_PLUGINS}]", "runner=base_toy"]
ENV = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
ENV.pop("HYDRA_FULL_ERROR", None)


def embodied(*args, cwd=ROOT, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "framework.cli", *args],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
        **kwargs,
    )


def start(*args, cwd=ROOT):
    return subprocess.Popen(
        [sys.executable, "-m", "framework.cli", *args],
        cwd=cwd,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_status(run, wanted="RUNNING", timeout=60.0):
    deadline = time.monotonic() + timeout
    while read_json(run / "status.json", {}).get("status") != wanted:
        assert time.monotonic() < deadline, f"{run} never became {wanted}"
        time.sleep(0.05)


def experiment_file(tmp_path, steps: int):
    conf = tmp_path / "conf" / "experiment"
    conf.mkdir(parents=True, exist_ok=True)
    (conf / "budget.yaml").write_text(f"# @package _global_\nname: budget\nrunner: {{steps: {steps}}}\n")
    return f"hydra.searchpath=[file://{tmp_path / 'conf'}]"


# ------------------------------------------------------------------------------ 2. the saved config
@pytest.mark.slow
def test_resume_keeps_the_config_a_run_started_with_and_reports_a_changed_file(tmp_path):
    search = experiment_file(tmp_path, steps=40)
    run = tmp_path / "run"
    proc = start(search, *TOY, "experiment=budget", "runner.sleep_s=0.05", f"hydra.run.dir={run}")
    wait_for_status(run)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 143, proc.stderr.read()
    experiment_file(tmp_path, steps=3)  # edited between the kill and the resume
    resumed = embodied("resume", str(run))
    assert resumed.returncode == 0, resumed.stderr
    assert "runner.steps (40 -> 3)" in resumed.stderr and "keeps the run's own config" in resumed.stderr
    assert OmegaConf.load(run / ".hydra" / "config.yaml").runner.steps == 40
    assert read_json(run / "status.json")["status"] == "COMPLETED"


# ------------------------------------------------------------------------------ 3. checkpoints stay
@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
def test_sweep_resume_keeps_an_unfinished_jobs_checkpoints_and_clears_its_results(tmp_path):
    sweep, marker = tmp_path / "sweep", tmp_path / "fail-"
    (tmp_path / "fail-1").touch()
    first = embodied("-m", *TOY, f"runner.fail_marker={marker}", "seed=0,1", f"hydra.sweep.dir={sweep}")
    assert first.returncode == 1, first.stderr
    (sweep / "1" / "checkpoints").mkdir()
    (sweep / "1" / "checkpoints" / "generation_12.bin").write_bytes(b"state")
    (sweep / "1" / "plan.json").write_text("{}")  # a stale result
    (tmp_path / "fail-1").unlink()
    resumed = embodied("resume", str(sweep))
    assert resumed.returncode == 0, resumed.stderr
    assert (sweep / "1" / "checkpoints" / "generation_12.bin").read_bytes() == b"state"
    assert not (sweep / "1" / "plan.json").exists()
    assert read_json(sweep / "1" / "status.json")["status"] == "COMPLETED"


# ------------------------------------------------------------------------------ 5. signals, exit code
def interrupted_run(tmp_path, *extra):
    run = tmp_path / "run"
    proc = start(*TOY, "runner.steps=400", "runner.sleep_s=0.05", *extra, f"hydra.run.dir={run}", cwd=tmp_path)
    wait_for_status(run)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 143
    return run


def live(pid: int) -> bool:
    try:
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_to_resume_reaches_its_run_which_ends_interrupted(tmp_path, sig, code):
    run = interrupted_run(tmp_path)
    proc = subprocess.Popen(
        [sys.executable, "-m", "framework.cli", "resume", str(run)],
        env=ENV,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    for delay in (0.0, 0.3):  # the run just started, then well inside it
        wait_for_status(run)
        time.sleep(delay)
        child = read_json(run / "status.json")["pid"]
        proc.send_signal(sig)  # to resume alone, not to its process group
        assert proc.wait(timeout=30) == code, proc.stderr.read()
        assert not live(child), "the resumed run outlived resume"
        assert read_json(run / "status.json")["status"] == "INTERRUPTED"
        assert not (run / ".lock").exists()
        if delay == 0.0:
            proc = subprocess.Popen(
                [sys.executable, "-m", "framework.cli", "resume", str(run)],
                env=ENV,
                stderr=subprocess.PIPE,
                text=True,
                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
            )


def test_resume_returns_the_runs_own_exit_code(tmp_path):
    (tmp_path / "needed.txt").write_text("x")
    run = interrupted_run(tmp_path, "runner.input_file=needed.txt")
    (tmp_path / "needed.txt").unlink()  # bad input now: the resumed run exits with 2
    resumed = embodied("resume", str(run))
    assert resumed.returncode == 2, resumed.stderr
    assert "runner.input_file: no file" in resumed.stderr
