"""Independent jobs side by side in forked worker processes: a runner's runs on all of a machine's cores.

``run_jobs(jobs, work, workers=W, on_message=...)`` calls ``work(job, send)`` for every job and returns
the results in the order of ``jobs``. With ``W > 1`` the jobs are shared out to W processes forked from
this one, so a worker starts with everything the parent has built: the registry (third-party plugins
included), compiled kernels, the run's parts; nothing is pickled but the jobs' results and messages.
``send(message)`` reaches the parent's ``on_message(index, message)`` (progress bars live in the parent).
A job's randomness must come from the job itself (e.g. ``ctx.rng(f"run{r}")``): then the results do not
depend on W or on which worker ran which job.

Failures: a job's exception is raised in the parent (the first one; the other workers are stopped);
a worker that dies (killed, out of memory) is a ``RuntimeError`` naming its exit code. Interruption:
workers ignore SIGINT, so Ctrl-C reaches the parent only; the parent stops the workers (SIGTERM,
default action) and re-raises; a parent killed outright takes its workers with it (Linux). Whatever a
job writes must therefore be written atomically.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import pickle
import queue
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from typing import Any

Send = Callable[[Any], None]


def available_cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def can_fork() -> bool:
    return "fork" in multiprocessing.get_all_start_methods()


def run_jobs(
    jobs: Sequence[Any],
    work: Callable[[Any, Send], Any],
    *,
    workers: int,
    on_message: Callable[[int, Any], None] | None = None,
) -> list[Any]:
    """``[work(job, send) for job in jobs]``, in up to ``workers`` forked processes (in this one for 1)."""
    on_message = on_message or (lambda index, message: None)
    workers = min(int(workers), len(jobs)) if can_fork() else 1
    if workers <= 1:
        return [work(job, lambda message, i=i: on_message(i, message)) for i, job in enumerate(jobs)]
    context = multiprocessing.get_context("fork")
    todo, done = context.SimpleQueue(), context.Queue()
    for i, job in enumerate(jobs):
        todo.put((i, job))
    for _ in range(workers):
        todo.put(None)
    processes = [
        context.Process(target=_serve, args=(work, todo, done, os.getpid()), daemon=True, name=f"embodied-worker-{k}")
        for k in range(workers)
    ]
    results: dict[int, Any] = {}
    try:
        for process in processes:
            process.start()
        while len(results) < len(jobs):
            try:
                kind, i, payload = done.get(timeout=0.5)
            except queue.Empty:
                dead = [p for p in processes if p.exitcode not in (None, 0)]
                if dead:
                    raise RuntimeError(
                        f"worker process {dead[0].name} died with exit code {dead[0].exitcode} "
                        "(killed or out of memory?)"
                    ) from None
                continue
            if kind == "message":
                on_message(i, payload)
            elif kind == "result":
                results[i] = payload
            else:
                raise pickle.loads(payload)
    finally:
        for process in processes:
            if process.is_alive():
                process.terminate()
        for process in processes:
            process.join()
    return [results[i] for i in range(len(jobs))]


def _serve(work, todo, done, parent: int) -> None:
    """A worker: jobs from ``todo`` until the ``None`` sentinel; messages, results and errors to ``done``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with(parent)
    while (item := todo.get()) is not None:
        i, job = item
        try:
            result = work(job, lambda message: done.put(("message", i, message)))
        except BaseException as error:  # noqa: BLE001 - every failure goes back to the parent
            done.put(("error", i, _pickled_error(error)))
            return
        done.put(("result", i, result))


def _die_with(parent: int) -> None:
    """Be killed when the parent dies (Linux's PR_SET_PDEATHSIG), so that a run killed with SIGKILL
    leaves no worker writing into its folder while it is resumed."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # no prctl (macOS): an orphaned worker finishes its jobs
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _pickled_error(error: BaseException) -> bytes:
    """The exception itself, with the worker's traceback as a note, where it pickles (a ``UserError``
    stays one and prints as one line); else a ``RuntimeError`` holding that traceback."""
    text = "".join(traceback.format_exception(error))
    try:
        error.add_note(f"in worker process {multiprocessing.current_process().name}:\n{text}")
        data = pickle.dumps(error)
        pickle.loads(data)
        return data
    except Exception:  # noqa: BLE001 - an exception that does not survive pickling
        return pickle.dumps(RuntimeError(f"in a worker process:\n{text}"))


class ProcessDied(RuntimeError):
    """A child process ended without a word: killed (SIGKILL, the OOM killer) or ``os._exit``."""


def call_in_child(fn: Callable[[], Any]) -> Any:
    """``fn()`` in a process forked from this one: its result, or its exception raised here (where it
    pickles); ``ProcessDied`` when the child dies without either. This process survives its child's
    death, e.g. a sweep's job process whose run was SIGKILLed or taken by the OOM killer (which picks
    the child, the one holding the memory). Without fork (macOS, Windows) ``fn()`` runs here."""
    if not can_fork():
        return fn()
    parent = os.getpid()
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into the caller's stack
        code = 0
        try:
            os.close(read_end)
            _die_with(parent)
            try:
                payload = pickle.dumps(("result", fn()))
            except BaseException as error:  # noqa: BLE001 - every outcome goes back to the parent
                payload = pickle.dumps(("error", _pickled_error(error)))
            with os.fdopen(write_end, "wb") as out:
                out.write(payload)
        except BaseException:  # noqa: BLE001
            code = 1
        finally:
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except Exception:  # noqa: BLE001
                    pass
            os._exit(code)
    os.close(write_end)
    try:
        with os.fdopen(read_end, "rb") as source:
            data = source.read()
    except BaseException:
        _end_child(pid)
        raise
    _, status = os.waitpid(pid, 0)
    if not data:
        if os.WIFSIGNALED(status):
            how = f"was killed by {signal.Signals(os.WTERMSIG(status)).name} (killed, or out of memory?)"
        else:
            how = f"ended with exit code {os.waitstatus_to_exitcode(status)} before it reported"
        raise ProcessDied(f"its process {pid} {how}")
    kind, payload = pickle.loads(data)
    if kind == "error":
        raise pickle.loads(payload)
    return payload


def _end_child(pid: int) -> None:
    """The parent is interrupted while its child runs: the child gets the same chance (SIGTERM), then goes."""
    try:
        os.kill(pid, signal.SIGTERM)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass
