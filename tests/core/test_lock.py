"""A run's folder lock (``framework.pipeline.hold_folder``): an OS lock, so exactly one live process
holds a folder, and the lock of a process that died in any way (SIGKILL, a zombie) is taken over."""

import multiprocessing
import os
import platform
import signal
import subprocess
import sys
import time

import pytest

from framework.errors import UserError
from framework.pipeline import hold_folder
from tests.conftest import ROOT


def _release(lock) -> None:
    if hasattr(lock, "release"):
        lock.release()
    else:  # the former pid-file lock returned its path
        lock.unlink(missing_ok=True)


def _contend(folder, start, done, results) -> None:
    start.wait()
    try:
        lock = hold_folder(folder)
    except UserError:
        results.put("refused")
        done.wait()
        return
    results.put("held")
    done.wait()  # hold it until every contender has tried
    _release(lock)


@pytest.mark.campaign
def test_exactly_one_of_many_racing_processes_holds_a_folder(tmp_path):
    context = multiprocessing.get_context("fork")
    contenders, trials = 4, 120
    for trial in range(trials):
        folder = tmp_path / f"t{trial}"
        start, done = context.Barrier(contenders), context.Barrier(contenders)
        results = context.Queue()
        processes = [context.Process(target=_contend, args=(folder, start, done, results)) for _ in range(contenders)]
        for p in processes:
            p.start()
        outcomes = [results.get(timeout=30) for _ in processes]
        for p in processes:
            p.join(timeout=30)
        assert outcomes.count("held") == 1, f"trial {trial}: {outcomes}"
        assert not (folder / ".lock").exists()  # the holder removed it on release


HOLDER = """
import sys, time
from framework.pipeline import hold_folder
from pathlib import Path
lock = hold_folder(Path(sys.argv[1]))
print("held", flush=True)
if sys.argv[2] == "sleep":
    time.sleep(600)
"""


def _start_holder(folder, then: str) -> subprocess.Popen:
    process = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(folder), then], cwd=ROOT, stdout=subprocess.PIPE, text=True
    )
    assert process.stdout.readline().strip() == "held"
    return process


def test_a_live_holder_is_named_and_a_sigkilled_holders_lock_is_taken_over(tmp_path):
    holder = _start_holder(tmp_path, "sleep")
    try:
        with pytest.raises(UserError, match=f"in use by process {holder.pid} on {platform.node()}"):
            hold_folder(tmp_path)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert (tmp_path / ".lock").exists()  # left behind by the killed process
    _release(hold_folder(tmp_path))


def test_a_zombie_holds_nothing(tmp_path):
    holder = _start_holder(tmp_path, "exit")
    deadline = time.monotonic() + 30
    while open(f"/proc/{holder.pid}/stat").read().split(")")[-1].split()[0] != "Z":
        assert time.monotonic() < deadline, "the holder did not exit"
        time.sleep(0.02)
    try:
        _release(hold_folder(tmp_path))  # its pid still exists (unreaped), but it holds no lock
    finally:
        holder.wait()


def test_a_lock_file_naming_a_live_but_unrelated_process_is_taken_over(tmp_path):
    # what a reused pid looks like: the file names a process that lives, but that process holds nothing
    (tmp_path / ".lock").write_text(f"{platform.node()} {os.getppid()}")
    _release(hold_folder(tmp_path))


def test_an_empty_lock_file_held_by_a_live_process_is_not_taken(tmp_path):
    # a run that created .lock but has not yet written its name into it holds the folder all the same
    import fcntl

    fd = os.open(tmp_path / ".lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    child = os.fork()
    if child == 0:
        try:
            hold_folder(tmp_path)
        except UserError:
            os._exit(0)
        os._exit(1)
    _, code = os.waitpid(child, 0)
    os.close(fd)
    assert os.waitstatus_to_exitcode(code) == 0, "the empty lock file was taken for stale"
