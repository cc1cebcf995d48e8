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

``workers="ray"`` sends every job as a task to a Ray cluster instead (``ray_address``, else
``RAY_ADDRESS``, else ``auto``: the cluster started on this machine). ``work`` and what it holds are then
pickled (Ray's cloudpickle) and rebuilt on the node that runs the job: the code is imported there, so
the project and every plugin must be installed on every node, and a job's files must go where every
node sees them (a shared file system; run folders are absolute paths). Messages come back through a
Ray queue. A job whose node or worker process dies is run again elsewhere (Ray's task retries,
``RAY_RETRIES``); a job's own exception is not retried. Ray is imported only here, only then.
``on_start(index, place)`` hears where each attempt of a job started (``host``, ``pid``, and the Ray
``node`` id or None), with any ``workers``.
"""

from __future__ import annotations

import ctypes
import importlib.util
import multiprocessing
import os
import pickle
import platform
import queue
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from framework.errors import ConfigError, UserError

Send = Callable[[Any], None]

RAY = "ray"  # ``workers=ray``: the jobs go to a Ray cluster
RAY_RETRIES = 3  # attempts after the first, for a job whose worker process or node died
RAY_MISSING = "Ray is not installed: pip install -e '.[ray]' (or `make ray-setup`, which builds .venv-ray)"


def available_cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def can_fork() -> bool:
    return "fork" in multiprocessing.get_all_start_methods()


def check_workers(value: Any) -> None:
    """A runner schema's ``workers``: None (one per core), a count >= 1 or ``ray``; else a ``ConfigError``."""
    if value is None:
        return
    if value == RAY:
        if importlib.util.find_spec("ray") is None:
            raise ConfigError(f"workers: ray needs Ray. {RAY_MISSING}")
        return
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"workers: a number of processes (>= 1) or {RAY}, got {value!r}")
    if value < 1:
        raise ConfigError(f"workers: must be >= 1, got {value!r}")


def worker_count(workers: int | str | None, jobs: int) -> int | str:
    """What ``run_jobs`` gets for a runner's ``workers``: ``ray`` as it is, None as one per core, at most one per job."""
    if workers == RAY:
        return RAY
    return max(1, min(int(workers or available_cores()), jobs))


def resolve_ray_address(configured: str | None) -> str:
    """The cluster ``workers=ray`` joins: the runner's ``ray_address``, else ``RAY_ADDRESS``, else ``auto``."""
    return configured or os.environ.get("RAY_ADDRESS") or "auto"


def ray_node() -> str | None:
    """The id of the Ray node this process runs on, when it is connected to Ray (never imports it)."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return None
    return ray.get_runtime_context().get_node_id()


def _place() -> dict[str, Any]:
    return {"host": platform.node(), "pid": os.getpid(), "node": ray_node()}


def run_jobs(
    jobs: Sequence[Any],
    work: Callable[[Any, Send], Any],
    *,
    workers: int | str,
    on_message: Callable[[int, Any], None] | None = None,
    on_start: Callable[[int, dict[str, Any]], None] | None = None,
    ray_address: str | None = None,
) -> list[Any]:
    """``[work(job, send) for job in jobs]``, in up to ``workers`` forked processes (in this one for 1),
    or as Ray tasks on the cluster at ``ray_address`` (``workers="ray"``)."""
    on_message = on_message or (lambda index, message: None)
    on_start = on_start or (lambda index, place: None)
    if workers == RAY:
        return _run_on_ray(jobs, work, resolve_ray_address(ray_address), on_message, on_start)
    workers = min(int(workers), len(jobs)) if can_fork() else 1
    if workers <= 1:
        results = []
        for i, job in enumerate(jobs):
            on_start(i, _place())
            results.append(work(job, lambda message, i=i: on_message(i, message)))
        return results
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
            elif kind == "start":
                on_start(i, payload)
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
        done.put(("start", i, _place()))
        try:
            result = work(job, lambda message: done.put(("message", i, message)))
        except BaseException as error:  # noqa: BLE001 - every failure goes back to the parent
            done.put(("error", i, _pickled_error(error, f"worker process {multiprocessing.current_process().name}")))
            return
        done.put(("result", i, result))


def _import_ray():
    try:
        import ray
    except ImportError:
        raise UserError(f"runner.workers=ray: {RAY_MISSING}") from None
    return ray


def _run_on_ray(jobs, work, address, on_message, on_start) -> list[Any]:
    """``run_jobs`` over a Ray cluster: one task per job, retried where its worker or node dies."""
    ray = _import_ray()
    from ray import cloudpickle
    from ray.util.queue import Queue
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    joined = not ray.is_initialized()  # inside a Ray task (a Ray launcher's sweep job) it already is
    if joined:
        try:
            ray.init(address=address, logging_level="WARNING", configure_logging=False)
        except ConnectionError as error:
            first = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise UserError(
                f"runner.workers=ray: no Ray cluster at {address!r} ({first}); start one with `ray start --head` "
                "or name it with RAY_ADDRESS or runner.ray_address"
            ) from None
    inbox, pending, results = None, {}, {}
    try:
        # the queue lives on this node, which the run cannot outlive anyway: the death of another node
        # (whose tasks are retried) must not take the messages of every job with it
        here = NodeAffinitySchedulingStrategy(node_id=ray.get_runtime_context().get_node_id(), soft=False)
        inbox = Queue(actor_options={"num_cpus": 0, "scheduling_strategy": here})
        shipped = ray.put(cloudpickle.dumps(work))
        task = ray.remote(_ray_job).options(max_retries=RAY_RETRIES, retry_exceptions=False)
        pending = {task.remote(shipped, i, job, inbox): i for i, job in enumerate(jobs)}

        def deliver():
            for i, kind, payload in inbox.get_nowait_batch(inbox.qsize()):
                (on_start if kind == "start" else on_message)(i, payload)

        while pending:
            finished, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
            deliver()  # a task puts its messages before it returns: they are all in by now
            for ref in finished:
                i = pending.pop(ref)
                try:
                    kind, payload = ray.get(ref)
                except ray.exceptions.RayError as error:  # its worker or node died once more than retried
                    first = str(error).strip().splitlines()[0] if str(error).strip() else ""
                    raise RuntimeError(
                        f"job {i}'s Ray task failed {RAY_RETRIES + 1} times: {type(error).__name__} {first}".strip()
                    ) from None
                if kind == "error":
                    raise pickle.loads(payload)
                results[i] = payload
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if inbox is not None:
            inbox.shutdown()
        if joined:
            ray.shutdown()
    return [results[i] for i in range(len(jobs))]


def _ray_job(shipped: bytes, i, job, inbox):
    """One job in a Ray worker: where it started and its messages into ``inbox``, then its result or
    error. ``work`` comes pickled and is loaded (its modules imported) after the start is recorded, so
    that an attempt whose node dies meanwhile is recorded too; fetching it with a blocking ``ray.get``
    here instead would lend the task's CPU to another task meanwhile (Ray does so for blocked tasks)."""
    from ray import cloudpickle

    inbox.put((i, "start", _place()))
    try:
        work = cloudpickle.loads(shipped)
        return "result", work(job, lambda message: inbox.put((i, "message", message)))
    except Exception as error:  # noqa: BLE001 - a job's failure goes back to the parent, not to Ray's retries
        return "error", _pickled_error(error, f"Ray task on {platform.node()} (node {ray_node()})")


def _die_with(parent: int) -> None:
    """Be killed when the parent dies (Linux's PR_SET_PDEATHSIG), so that a run killed with SIGKILL
    leaves no worker writing into its folder while it is resumed."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # no prctl (macOS): an orphaned worker finishes its jobs
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _pickled_error(error: BaseException, where: str) -> bytes:
    """The exception itself, with the traceback of ``where`` it was raised as a note, where it pickles (a
    ``UserError`` stays one and prints as one line); else a ``RuntimeError`` holding that traceback."""
    text = "".join(traceback.format_exception(error))
    try:
        error.add_note(f"in {where}:\n{text}")
        data = pickle.dumps(error)
        pickle.loads(data)
        return data
    except Exception:  # noqa: BLE001 - an exception that does not survive pickling
        return pickle.dumps(RuntimeError(f"in {where}:\n{text}"))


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
                payload = pickle.dumps(("error", _pickled_error(error, f"child process {os.getpid()}")))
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
