"""Ctrl-C and SIGTERM as a recorded request, raised where raising is safe.

A signal handler that raises at whatever bytecode the main thread happens to run loses the signal in
places that swallow exceptions (numba compiles through llvmlite's ctypes callbacks, where an exception
is "ignored") and breaks code that is not written to be unwound at any point (``Thread.join``
interrupted by an exception marks a live thread as stopped; a CP-SAT search left running in its thread
then aborts the process at exit: "terminate called without an active exception").

``install()`` (the ``embodied`` command does it first thing) replaces the SIGINT and SIGTERM handlers:

* the first signal is recorded (``requested()``), every ``stoppable`` registered stops its work
  (CP-SAT's ``StopSearch``; ``resume`` forwards the signal to its child);
* the handler then raises ``KeyboardInterrupt`` (SIGINT) or ``framework.errors.Terminated`` (SIGTERM)
  unless the main thread is inside ``deferred()`` (a solver wait: the exception is raised after it by
  ``check()``), inside llvmlite (numba compiling: raising there is swallowed), or already handling the
  interruption (an ``except KeyboardInterrupt`` or ``finally`` clause on its way out);
* until the command ``acknowledge()``s it, the request is delivered again every ``REDELIVER_S``
  seconds, so an exception that was swallowed after all (a ``__del__``, a callback) comes back.

Without ``install()`` (a library user, a test) nothing changes: ``check()`` never raises and
``deferred`` and ``stoppable`` only register their stop function for nobody to call.
"""

from __future__ import annotations

import _thread
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

#: Seconds between deliveries of a request the main thread has not acted on yet.
REDELIVER_S = 0.2
SIGNALS = (signal.SIGINT, signal.SIGTERM)
CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}  # 128 + the signal's number

_pending: int | None = None
_acknowledged = False
_installed: dict[int, object] = {}  # signal -> the handler it had before install()
_stoppers: dict[int, Callable[[int], object]] = {}
_deferred = 0  # depth of deferred() in the main thread
_simulated = 0  # redeliveries on their way to the handler (they stop nothing again)
_native = 0  # threads inside native code that must end before the interpreter does
_lock = threading.Lock()


def exception_for(signum: int) -> KeyboardInterrupt:
    from framework.errors import Terminated

    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return Terminated(f"signal {signum}")


def exit_code(error: BaseException) -> int:
    """130 for Ctrl-C, 143 for SIGTERM (``Terminated``)."""
    from framework.errors import Terminated

    return 143 if isinstance(error, Terminated) else 130


def requested() -> int | None:
    """The first signal received since ``install()`` (or ``reset()``), or None."""
    return _pending


def check() -> None:
    """Raise the interruption requested, if any (a safe point of a long loop, or after a solve)."""
    if _pending is not None:
        raise exception_for(_pending)


def acknowledge() -> None:
    """The command has acted on the request (it is exiting with 130/143): deliver it no more."""
    global _acknowledged
    with _lock:
        _acknowledged = True
    # CPython marks a KeyboardInterrupt that ended a string exec/eval (dataclasses and namedtuple
    # build their methods that way at import) as unhandled even when a caller catches it, and under
    # ``python -m`` then exits by SIGINT (-2) instead of with our code. The next string eval clears
    # that mark.
    exec("None")


def reset() -> None:
    """Forget any request (a forked worker process starts clean)."""
    global _pending, _acknowledged, _simulated, _deferred
    _pending, _acknowledged, _simulated, _deferred = None, False, 0, 0


def installed() -> bool:
    return bool(_installed)


def install() -> None:
    """Take over SIGINT and SIGTERM in this (main) thread. SIGINT inherited as ignored (a shell's
    background job) stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in SIGNALS:
        if signum in _installed:
            continue
        previous = signal.getsignal(signum)
        if signum == signal.SIGINT and previous == signal.SIG_IGN:
            continue
        _installed[signum] = previous
        signal.signal(signum, _handler)


def uninstall() -> None:
    """Give SIGINT and SIGTERM back the handlers they had before ``install()``."""
    with _lock:
        for signum, previous in list(_installed.items()):
            signal.signal(signum, previous)  # type: ignore[arg-type]
            del _installed[signum]


def native_running() -> bool:
    """Whether a thread is still inside native code (a CP-SAT search that would not stop in time):
    the interpreter's normal exit would abort the process under it."""
    return _native > 0


@contextmanager
def native_call() -> Iterator[None]:
    """Around a native call in a worker thread (``Solve``): counted by ``native_running``."""
    global _native
    with _lock:
        _native += 1
    try:
        yield
    finally:
        with _lock:
            _native -= 1


@contextmanager
def stoppable(stop: Callable[[int], object]) -> Iterator[None]:
    """Register ``stop(signum)``, called by the handler on every real signal (and at once when one
    was received already), for the duration of the block. It must be quick and must not raise."""
    key = id(stop)
    _stoppers[key] = stop
    try:
        if _pending is not None:
            stop(_pending)
        yield
    finally:
        _stoppers.pop(key, None)


@contextmanager
def deferred(raise_after: bool = True) -> Iterator[None]:
    """In the main thread: the handler records signals without raising inside the block; with
    ``raise_after``, one received is raised when the block ends (normally)."""
    global _deferred
    main = threading.current_thread() is threading.main_thread()
    if main:
        _deferred += 1
    try:
        yield
    finally:
        if main:
            _deferred -= 1
    if raise_after and _installed:
        check()


def _in_llvmlite(frame) -> bool:
    while frame is not None:
        if "llvmlite" in frame.f_code.co_filename:
            return True
        frame = frame.f_back
    return False


def _handling() -> bool:
    """Whether the main thread is already unwinding or handling an interruption."""
    return isinstance(sys.exc_info()[1], KeyboardInterrupt)


def _handler(signum: int, frame) -> None:
    global _pending, _simulated
    simulated = _simulated > 0
    if simulated:
        _simulated -= 1
    else:
        if _pending is None:
            _pending = signum
            threading.Thread(target=_redeliver, name="embodied-interrupt", daemon=True).start()
        for stop in list(_stoppers.values()):
            try:
                stop(signum)
            except Exception:  # noqa: BLE001 - a stop function must never keep the signal from its effect
                pass
    if _pending is None or _acknowledged or _deferred or _in_llvmlite(frame) or _handling():
        return
    raise exception_for(_pending)


def _redeliver() -> None:
    global _simulated
    while True:
        time.sleep(REDELIVER_S)
        # Under the lock that acknowledge() and uninstall() take: a redelivery after the command let the
        # signal go would reach Python's default handler, a KeyboardInterrupt past main()'s exit code.
        with _lock:
            if _acknowledged or _pending is None or not _installed:
                return
            if _deferred or _pending not in _installed:
                continue
            _simulated += 1
            _thread.interrupt_main(_pending)
