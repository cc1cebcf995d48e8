"""Runs never mix, never escape outputs/, never report an interrupted or non-finite result as complete."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from framework.results import NonFiniteError, atomic_write_json, claim_folder
from tests.conftest import FIXTURE_PLUGINS, ROOT, read_json

TOY = [f"plugins.paths=[{FIXTURE_PLUGINS}]", "runner=base_toy"]


def strict_json(path: Path):
    def refuse(constant):
        raise ValueError(f"{path}: {constant} is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def start(*args, cwd=ROOT):
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "framework.cli", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(path: Path, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.1)


# ----------------------------------------------------------------------------------- 1. unique folders
def test_claimed_folders_are_unique_under_contention(tmp_path):
    claimed: list[Path] = []
    threads = [threading.Thread(target=lambda: claimed.append(claim_folder(tmp_path / "same"))) for _ in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(claimed)) == 16 and all(p.is_dir() for p in claimed)
    assert sorted(p.name for p in claimed)[:2] == ["same", "same-10"]


@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_two_runs_and_two_sweeps_started_together_never_share_a_folder(tmp_path):
    runs = [start(*TOY, f"seed={s}", "name=twin", cwd=tmp_path) for s in (1, 2)]
    sweeps = [start("-m", *TOY, f"seed={s},{s + 10}", "name=twins", cwd=tmp_path) for s in (3, 4)]
    for p in runs + sweeps:
        assert p.wait(timeout=120) == 0, p.stderr.read()
    run_dirs = sorted((tmp_path / "outputs" / "runs").iterdir())
    assert len(run_dirs) == 2
    for d in run_dirs:  # each folder's recorded overrides are the run whose metrics it holds
        overrides = (d / ".hydra" / "overrides.yaml").read_text()
        assert f"seed={read_json(d / 'metrics.json')['seed']}" in overrides
    sweep_dirs = sorted((tmp_path / "outputs" / "sweeps").iterdir())
    assert len(sweep_dirs) == 2
    for d in sweep_dirs:
        assert "2 of 2 jobs completed" in (d / "summary.md").read_text()
        assert len({read_json(d / str(j) / "metrics.json")["seed"] for j in (0, 1)}) == 2


# --------------------------------------------------------------------------------------- 2. names
@pytest.mark.parametrize("name", ["x/../../../../elsewhere", "a/b", "..", ".hidden", "tab\there"])
def test_a_name_that_is_not_a_folder_name_is_refused(cli, tmp_path, name):
    result = cli(*TOY, f"name={name}", cwd=tmp_path)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result
    assert "is not a name" in result.stderr
    assert not any(tmp_path.rglob("*.json")) and not (tmp_path.parent / "elsewhere").exists()


# ------------------------------------------------------------------------------------ 3. interruptions
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_is_recorded_as_interrupted(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = start(*TOY, "runner.steps=400", "runner.sleep_s=0.05", f"hydra.run.dir={out}")
    wait_for(out / "status.json")
    time.sleep(0.5)
    proc.send_signal(sig)
    assert proc.wait(timeout=30) == code, proc.stderr.read()
    assert read_json(out / "status.json")["status"] == "INTERRUPTED"
    assert not (out / "metrics.json").exists()


@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_writes_its_summary_and_resume_reruns_the_rest(tmp_path):
    sweep = tmp_path / "sweep"
    proc = start("-m", *TOY, "runner.steps=30", "runner.sleep_s=0.05", "seed=range(4)", f"hydra.sweep.dir={sweep}")
    wait_for(sweep / "1" / "status.json")
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130, proc.stderr.read()
    statuses = [read_json(sweep / str(j) / "status.json", {"status": "MISSING"})["status"] for j in range(4)]
    assert statuses == ["COMPLETED", "INTERRUPTED", "MISSING", "MISSING"]
    assert "1 of 4 jobs completed (1 interrupted, 2 missing)" in (sweep / "summary.md").read_text()
    kept = (sweep / "0" / "metrics.json").read_bytes()
    resumed = subprocess.run(
        [sys.executable, "-m", "framework.cli", "resume", str(sweep)], capture_output=True, text=True
    )
    assert resumed.returncode == 0 and "resuming 3 job(s)" in resumed.stderr, resumed.stderr
    assert (sweep / "0" / "metrics.json").read_bytes() == kept
    assert "4 of 4 jobs completed" in (sweep / "summary.md").read_text()


# ------------------------------------------------------------------------------ 4. joblib workers
def _job_pids(sweep: Path) -> list[int]:
    return [read_json(p)["pid"] for p in sweep.glob("*/status.json") if read_json(p).get("pid")]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_joblib_workers_die_with_their_sweep(tmp_path, sig):
    sweep = tmp_path / "sweep"
    proc = start(
        "-m",
        *TOY,
        "runner.steps=600",
        "runner.sleep_s=0.05",
        "seed=range(4)",
        f"hydra.sweep.dir={sweep}",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    )
    wait_for(sweep / "0" / "status.json")
    wait_for(sweep / "1" / "status.json")
    workers = _job_pids(sweep)
    assert workers and proc.pid not in workers
    proc.send_signal(sig)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers), "a worker outlived its sweep"
    assert {read_json(sweep / str(j) / "status.json")["status"] for j in (0, 1)} == {"INTERRUPTED"}


def test_resume_refuses_to_run_beside_a_live_sweep(tmp_path):
    sweep = tmp_path / "sweep"
    result = subprocess.run(
        [sys.executable, "-m", "framework.cli", "-m", *TOY, "seed=0,1", f"hydra.sweep.dir={sweep}"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (sweep / ".sweep.pid").write_text(f"{sleeper.pid}\n")
        refused = subprocess.run(
            [sys.executable, "-m", "framework.cli", "resume", str(sweep)], capture_output=True, text=True
        )
        assert refused.returncode == 2 and "is still running" in refused.stderr, refused.stderr
    finally:
        sleeper.kill()


# ------------------------------------------------------------------------------ 5. non-finite numbers
def test_result_files_never_hold_nan_or_infinity(tmp_path):
    with pytest.raises(NonFiniteError, match=r"m\.json\.cost\[1\] is inf"):
        atomic_write_json(tmp_path / "m.json", {"cost": [1.0, float("inf")]})
    assert not (tmp_path / "m.json").exists()


def test_a_run_reporting_nan_fails_naming_the_metric(cli, tmp_path):
    out = tmp_path / "r"
    result = cli(*TOY, "runner.nan_metric=true", f"hydra.run.dir={out}")
    assert result.returncode == 1 and "metrics.json.total is nan" in result.stderr, result
    assert read_json(out / "status.json")["status"] == "FAILED" and not (out / "metrics.json").exists()


# ----------------------------------------------------------------------------------------- 7. resume
@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
@pytest.mark.parametrize("name", ["odd(name)[x]=1 it's", "säge"])
def test_resume_works_from_anywhere_on_any_name_and_clears_stale_results(tmp_path, name):
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir(), elsewhere.mkdir()
    (work / "needed.txt").write_text("x")
    sweep = work / "sweeps" / name
    quoted = "'" + str(sweep).replace("'", "\\'") + "'"
    args = [
        "-m",
        *TOY,
        "runner.input_file=needed.txt",
        "runner.fail_marker=fail-",
        "seed=0,1",
        f"hydra.sweep.dir={quoted}",
        "name='säge'" if name == "säge" else "name=odd",
    ]
    (work / "fail-1").touch()
    first = subprocess.run([sys.executable, "-m", "framework.cli", *args], cwd=work, capture_output=True, text=True)
    assert first.returncode == 1, first.stderr
    (sweep / "1" / "stale.json").write_text("{}")
    (work / "fail-1").unlink()
    resumed = subprocess.run(
        [sys.executable, "-m", "framework.cli", "resume", str(sweep)], cwd=elsewhere, capture_output=True, text=True
    )
    assert resumed.returncode == 0, resumed.stderr
    assert read_json(sweep / "1" / "status.json")["status"] == "COMPLETED"
    assert not (sweep / "1" / "stale.json").exists()


@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
def test_corrupt_sweep_files_are_one_line(cli, tmp_path):
    sweep = tmp_path / "sweep"
    assert cli("-m", *TOY, "seed=0,1", f"hydra.sweep.dir={sweep}").returncode == 0
    (sweep / "1" / "status.json").write_text("{not json")
    resumed = cli("resume", str(sweep))
    assert resumed.returncode == 0 and "resuming 1 job(s)" in resumed.stderr, resumed
    (sweep / "multirun.yaml").write_text("hydra: [unclosed")
    broken = cli("resume", str(sweep))
    assert broken.returncode == 2 and len(broken.stderr.strip().splitlines()) == 1, broken
    assert "multirun.yaml: unreadable" in broken.stderr


# ----------------------------------------------------------------------------------- 8. one-line errors
@pytest.mark.parametrize(
    "override, message",
    [
        ("seed=-1", "seed=-1: a seed is a whole number"),
        ("task_planner=nosuch", "task_planner=nosuch: no such option of 'task_planner'; options: cpsat_automaton"),
        ("runner.stpes=3", "runner.stpes: unknown parameter.*Did you mean 'steps'"),
        ("runner.steps=many", "runner.steps: Value 'many'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(cli, tmp_path, override, message):
    import re

    result = cli(*TOY, override, f"hydra.run.dir={tmp_path / 'r'}")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result
    assert re.search(message, result.stderr), result


@pytest.mark.slow
def test_ctrl_c_during_resume_stops_it_and_keeps_the_summary(tmp_path):
    sweep, marker = tmp_path / "sweep", tmp_path / "fail-"
    for seed in (0, 1):
        (tmp_path / f"fail-{seed}").touch()
    first = subprocess.run(
        [
            sys.executable,
            "-m",
            "framework.cli",
            "-m",
            *TOY,
            "runner.steps=200",
            "runner.sleep_s=0.05",
            f"runner.fail_marker={marker}",
            "seed=0,1",
            f"hydra.sweep.dir={sweep}",
        ],
        capture_output=True,
        text=True,
    )
    assert first.returncode == 1, first.stderr
    for seed in (0, 1):
        (tmp_path / f"fail-{seed}").unlink()
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "framework.cli", "resume", str(sweep)],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while read_json(sweep / "0" / "status.json", {}).get("status") != "RUNNING":
        assert time.monotonic() < deadline, "job 0 never started again"
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground process group
    assert proc.wait(timeout=30) == 130, proc.stderr.read()
    assert read_json(sweep / "0" / "status.json")["status"] == "INTERRUPTED"
    assert "0 of 2 jobs completed (1 failed, 1 interrupted)" in (sweep / "summary.md").read_text()


@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_an_interrupted_run_resumes_in_its_own_folder_from_anywhere(tmp_path):
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir(), elsewhere.mkdir()
    (work / "needed.txt").write_text("x")
    out = work / "run"
    proc = start(
        *TOY,
        "runner.steps=150",
        "runner.sleep_s=0.05",
        "runner.input_file=needed.txt",
        f"hydra.run.dir={out}",
        cwd=work,
    )
    wait_for(out / "status.json")
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 143
    (out / "checkpoint.txt").write_text("kept")  # a runner's own files stay for it to continue from
    resumed = subprocess.run(
        [sys.executable, "-m", "framework.cli", "resume", str(out)],
        cwd=elsewhere,
        capture_output=True,
        text=True,
        env={**os.environ, "EMBODIED_NO_PROGRESS": "1"},
        timeout=120,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert read_json(out / "status.json")["status"] == "COMPLETED" and (out / "checkpoint.txt").exists()
    again = subprocess.run([sys.executable, "-m", "framework.cli", "resume", str(out)], capture_output=True, text=True)
    assert again.returncode == 0 and "already completed" in again.stderr
