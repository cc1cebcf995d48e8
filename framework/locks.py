"""Folder locks: an OS lock (``fcntl.flock``) on ``<folder>/.lock``, held for as long as the process holds
the folder.

The kernel releases a ``flock`` when the last descriptor of the lock file closes, that is when the process
ends however it ends (SIGKILL, OOM killer, a zombie waiting for its parent): no pid is ever guessed to be
alive or dead, and a lock file that exists but is not locked (left by a killed run, or just created by a
run that has not locked it yet) is never mistaken for either. The file's text (host and pid) only names
the holder in the message.

While a folder is held, its identity (device and inode) is remembered: ``check_writable`` refuses to
write under a held folder that was deleted or replaced, instead of silently recreating it.

Use ``hold(folder)`` for a run's folder and ``hold(folder, name=".sweep.lock")`` for a sweep's;
``holder(folder)`` tells, without taking it, whether a live process holds it.
"""

from __future__ import annotations

import fcntl
import os
import platform
from pathlib import Path

from framework.errors import UserError

LOCK_NAME = ".lock"


class FolderInUse(UserError):
    """Another live process holds the folder."""


class FolderGone(UserError):
    """A held folder was deleted (or replaced by another one) while its holder ran."""


_HELD: dict[str, FolderLock] = {}


class FolderLock:
    """A held folder: ``release()`` (or the process's end) frees it."""

    def __init__(self, folder: Path, lock_path: Path, fd: int):
        self.folder, self.path, self.fd = folder, lock_path, fd
        stat = os.stat(folder)
        self.identity = (stat.st_dev, stat.st_ino)

    def gone(self) -> bool:
        """Whether the folder no longer exists at its path, or another folder stands there."""
        try:
            stat = os.stat(self.folder)
        except OSError:
            return True
        return (stat.st_dev, stat.st_ino) != self.identity

    def check(self) -> None:
        """``FolderGone`` when the folder was deleted or replaced since it was taken."""
        if self.gone():
            raise FolderGone(
                f"{self.folder} was deleted during the run; nothing more is written there (it is not recreated)"
            )

    def release(self) -> None:
        if self.fd < 0:
            return
        _HELD.pop(str(self.folder), None)
        try:  # remove the file while still holding it, and only if it is still ours
            if os.path.samestat(os.fstat(self.fd), os.stat(self.path)):
                os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = -1

    def __enter__(self) -> FolderLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _text(fd: int) -> str:
    try:
        return os.pread(fd, 200, 0).decode(errors="replace").strip()
    except OSError:
        return ""


def _describe(text: str) -> str:
    host, _, pid = text.partition(" ")
    return f"process {pid} on {host}" if pid else "another process"


def hold(folder: str | os.PathLike, name: str = LOCK_NAME) -> FolderLock:
    """Take ``folder`` (created when missing) for this process, or ``FolderInUse`` naming the live holder.

    ``OSError`` (a read-only or full file system) propagates: the caller words it."""
    folder = Path(folder).absolute()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    for _ in range(100):
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            text = _text(fd)
            os.close(fd)
            raise FolderInUse(
                f"{folder} is in use by {_describe(text)}; wait for it to end or choose another folder (hydra.run.dir)"
            ) from None
        except BaseException:
            os.close(fd)
            raise
        try:  # the holder we waited on may have removed the file we locked: lock the one at the path
            current = os.stat(path)
        except FileNotFoundError:
            current = None
        if current is None or not os.path.samestat(os.fstat(fd), current):
            os.close(fd)
            continue
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{platform.node()} {os.getpid()}\n".encode(), 0)
        except OSError:  # a full disk: the lock holds all the same, only the holder's name is missing
            pass
        lock = FolderLock(folder, path, fd)
        _HELD[str(folder)] = lock
        return lock
    raise FolderInUse(f"{folder}: could not take its lock {path}")


def holder(folder: str | os.PathLike, name: str = LOCK_NAME) -> str | None:
    """``"process PID on HOST"`` while a live process holds ``folder``, else None (this process's own
    locks count as held)."""
    folder = Path(folder).absolute()
    own = _HELD.get(str(folder))
    if own is not None and own.path.name == name:
        return f"process {os.getpid()} on {platform.node()}"
    try:
        fd = os.open(folder / name, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _describe(_text(fd))
    finally:
        os.close(fd)
    return None


def check_writable(path: str | os.PathLike) -> None:
    """``FolderGone`` when ``path`` lies under a folder this process holds that was deleted or replaced."""
    if not _HELD:
        return
    path = Path(path).absolute()
    for lock in list(_HELD.values()):
        if path.is_relative_to(lock.folder):
            lock.check()
