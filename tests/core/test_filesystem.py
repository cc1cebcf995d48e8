"""Outputs the file system will not take: a read-only or full file system, an immutable ``status.json``,
a run folder deleted mid-run. Each ends in one line, a non-zero exit, and a ``status.json`` that never
says RUNNING or COMPLETED for a run that is not.

The file systems are real ones: a small ``tmpfs`` mounted read-only or filled up (as root, which
``chmod`` does not stop; skipped where mounting is not allowed), ``chattr +i`` for the immutable file."""

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import FIXTURE_PLUGINS, ROOT, run_cli

TOY = [f"plugins.paths=[{FIXTURE_PLUGINS}]", "runner=base_toy"]
SLOW_TOY = [*TOY, "runner.steps=30", "runner.sleep_s=0.1"]


def one_error_line(stderr: str) -> str:
    lines = [line for line in stderr.strip().splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    return lines[0]


def status_of(folder: Path):
    path = folder / "status.json"
    return json.loads(path.read_text())["status"] if path.exists() else None


@pytest.fixture
def mount_tmpfs(tmp_path):
    """``mount_tmpfs(name, size_kb, ro)``: a fresh tmpfs under tmp_path, unmounted afterwards."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a tmpfs needs root")
    mounted = []

    def mount(name: str, size_kb: int = 256, ro: bool = False) -> Path:
        point = tmp_path / name
        point.mkdir()
        options = f"size={size_kb}k" + (",ro" if ro else "")
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)], capture_output=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
        mounted.append(point)
        return point

    yield mount
    for point in mounted:
        subprocess.run(["umount", "-l", str(point)], check=False)


def fill(folder: Path) -> None:
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        while True:
            os.write(fd, b"\0" * 4096)
    except OSError:
        pass
    finally:
        os.close(fd)


def start(*args, cwd):
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    env.pop("HYDRA_FULL_ERROR", None)
    return subprocess.Popen(
        [sys.executable, "-m", "framework.cli", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_running(folder: Path, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while status_of_safe(folder) != "RUNNING":
        assert time.monotonic() < deadline, f"{folder} never started"
        time.sleep(0.05)


def status_of_safe(folder: Path):
    try:
        return status_of(folder)
    except (OSError, ValueError):
        return None


# ----------------------------------------------------------------------------------------- read-only
def test_a_read_only_run_dir_is_one_line(mount_tmpfs):
    ro = mount_tmpfs("ro", ro=True)
    result = run_cli(*TOY, f"hydra.run.dir={ro}/run", cwd=ro.parent)
    assert result.returncode != 0
    assert one_error_line(result.stderr) == f"error: the run's folder: cannot write {ro}/run: Read-only file system"


@pytest.mark.parametrize("mode", ["run", "sweep"])
def test_read_only_default_outputs_are_one_line(mount_tmpfs, mode):
    ro = mount_tmpfs("ro", ro=True)
    result = run_cli(*(["-m", *TOY, "seed=1,2"] if mode == "sweep" else TOY), cwd=ro)
    assert result.returncode != 0
    expected = "error: the run's folder: cannot write outputs: Read-only file system"
    if mode == "run":
        assert one_error_line(result.stderr) == expected
    else:  # Hydra also warns that sweep.py's on_multirun_start callback met the same error
        assert [ln for ln in result.stderr.splitlines() if ln.startswith("error: ")] == [expected], result.stderr
    assert "Traceback" not in result.stderr and "exception formatting" not in result.stderr


# -------------------------------------------------------------------------------------------- full
def test_a_full_disk_at_start_is_one_line(mount_tmpfs):
    full = mount_tmpfs("full", size_kb=64)
    fill(full)
    result = run_cli(*TOY, f"hydra.run.dir={full}/run", cwd=full.parent)
    assert result.returncode != 0
    assert one_error_line(result.stderr) == f"error: the run's folder: cannot write {full}/run: No space left on device"
    assert status_of(full / "run") is None


def test_a_full_disk_mid_run_is_one_line_and_recorded_as_failed(mount_tmpfs):
    full = mount_tmpfs("full", size_kb=256)
    run = full / "run"
    process = start(*SLOW_TOY, f"hydra.run.dir={run}", cwd=full.parent)
    wait_running(run)
    fill(full)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode != 0
    line = one_error_line(stderr)
    assert "No space left on device" in line and "status.json says FAILED" in line
    assert "the traceback is in" not in line
    assert status_of(run) == "FAILED"


# --------------------------------------------------------------------------------------- immutable
def _chattr(flag: str, path: Path) -> None:
    if os.geteuid() != 0 or not shutil.which("chattr"):
        pytest.skip("chattr needs root")
    done = subprocess.run(["chattr", flag, str(path)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"chattr {flag} is not supported here: {done.stderr.decode().strip()}")


def test_an_immutable_status_mid_run_is_reported_not_claimed(tmp_path):
    run = tmp_path / "run"
    process = start(*SLOW_TOY, f"hydra.run.dir={run}", cwd=tmp_path)
    wait_running(run)
    try:
        _chattr("+i", run / "status.json")
        _, stderr = process.communicate(timeout=120)
    finally:
        subprocess.run(["chattr", "-i", str(run / "status.json")], check=False)
        process.kill()
    assert process.returncode != 0
    line = one_error_line(stderr)
    assert "status.json could not record COMPLETED (Operation not permitted) and still says RUNNING" in line
    assert "the traceback is in" not in line


def test_an_immutable_status_at_start_is_one_line(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "status.json").write_text('{"status": "FAILED"}\n')
    _chattr("+i", run / "status.json")
    try:
        result = run_cli(*TOY, f"hydra.run.dir={run}", cwd=tmp_path)
    finally:
        subprocess.run(["chattr", "-i", str(run / "status.json")], check=False)
    assert result.returncode != 0
    assert one_error_line(result.stderr) == (
        f"error: {run}: the run cannot start: cannot write {run}/status.json: Operation not permitted"
    )
    assert status_of(run) == "FAILED"  # the former run's status, untouched


# ----------------------------------------------------------------------------------------- deleted
def test_a_run_folder_deleted_mid_run_is_not_recreated(tmp_path):
    run = tmp_path / "run"
    process = start(*SLOW_TOY, f"hydra.run.dir={run}", cwd=tmp_path)
    wait_running(run)
    shutil.rmtree(run)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode != 0
    assert (
        one_error_line(stderr) == f"error: {run} was deleted during the run; nothing more is written there "
        "(it is not recreated)"
    )
    assert not run.exists()


def test_the_run_context_refuses_to_write_into_a_deleted_held_folder(tmp_path):
    from framework import locks, results

    folder = tmp_path / "held"
    lock = locks.hold(folder)
    try:
        results.atomic_write_text(folder / "sub" / "a.txt", "fine")
        shutil.rmtree(folder)
        with pytest.raises(locks.FolderGone, match="was deleted during the run"):
            results.atomic_write_text(folder / "sub" / "b.txt", "not written")
        assert not folder.exists()
    finally:
        lock.release()
    assert ROOT.exists()
