"""An exclusive lock per output folder: one process writes into a folder at a time.

`output_lock(folder)` holds ``fcntl.flock`` on ``folder/.exudyn-drive.lock`` for the block; a
second process asking for the same folder is refused at once with one line naming the holder
(its pid, machine and start time, which the holder writes into the lock file). The kernel
releases the lock when its process ends, however it ends, so a killed run never leaves a stale
lock; the lock file itself is removed on release (after checking that it is still the file
that was locked, so that a process that opened it meanwhile locks afresh). Within one process
the lock is reentrant: a command that holds it may call functions that take it again.

A folder the lock created is removed again if it is empty when the lock is released (a command
refused after taking the lock leaves nothing behind).

Limits: where ``fcntl`` is missing (Windows) or the file system refuses locks, the block runs
without a lock. On network file systems flock works only where the server supports it.
"""
from __future__ import annotations

import datetime
import errno
import os
import socket
import threading
from contextlib import contextmanager
from pathlib import Path

from .atomic import OutputError, reason
from .folder import check_folder_name
from .names import LOCK_NAME

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

_held: dict[str, list] = {}  # real path of the folder -> [fd or None, depth]
_guard = threading.Lock()


def holds_lock(folder: str | Path) -> bool:
    """Whether this process holds the lock of ``folder``."""
    with _guard:
        return os.path.realpath(folder) in _held


def _holder(path: Path) -> str:
    try:
        text = path.read_text(errors="replace").strip()
    except OSError:
        text = ""
    return text.splitlines()[0][:200] if text else "holder unknown"


def _acquire(folder: Path) -> int | None:
    path = folder / LOCK_NAME
    for _ in range(50):
        try:
            folder.mkdir(parents=True, exist_ok=True)  # again: another process may just have removed it, empty
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
        except FileNotFoundError:
            continue
        except OSError as e:
            raise OutputError(f"output folder {str(folder)!r}: cannot create its lock file ({reason(e)})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(f"output folder {str(folder)!r}: in use by another exudyn-drive process "
                              f"({_holder(path)}); wait until it has finished or choose another folder") from None
        except OSError as e:
            os.close(fd)
            if e.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                return None  # no locks on this file system: documented limit
            raise OutputError(f"output folder {str(folder)!r}: cannot lock it ({reason(e)})") from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if not same:  # removed (released) between our open and our lock: lock the new file
            os.close(fd)
            continue
        stamp = datetime.datetime.now().isoformat(timespec="seconds")
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}, since {stamp}\n".encode())
        except OSError:
            pass  # a full disk: the lock holds all the same
        return fd
    raise OutputError(f"output folder {str(folder)!r}: cannot lock it (its lock file keeps changing)")


def _release(folder: Path, fd: int | None) -> None:
    if fd is None:
        return
    path = folder / LOCK_NAME
    try:
        if os.path.samestat(os.fstat(fd), os.stat(path)):
            os.unlink(path)  # while still locked: nobody can hold this file after us
    except OSError:
        pass
    os.close(fd)


@contextmanager
def output_lock(folder: str | Path):
    """Hold the exclusive lock of ``folder`` (created if missing) for the block; `OutputError` if taken."""
    folder = check_folder_name(folder)
    key = os.path.realpath(folder)
    with _guard:
        entry = _held.get(key)
        if entry is not None:
            entry[1] += 1
    if entry is not None:
        try:
            yield folder
        finally:
            with _guard:
                entry[1] -= 1
        return
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"output folder {str(folder)!r}: exists and is not a folder")
    created = [p for p in [folder, *folder.parents] if not os.path.lexists(p)]  # removed again if left empty
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"output folder {str(folder)!r}: cannot create it ({reason(e)})") from None
    fd = _acquire(folder) if fcntl is not None else None
    with _guard:
        _held[key] = entry = [fd, 1]
    try:
        yield folder
    finally:
        with _guard:
            entry[1] -= 1
            last = entry[1] == 0
            if last:
                _held.pop(key, None)
        if last:
            _release(folder, fd)
            for p in created:  # a refused command leaves no empty folder behind
                try:
                    p.rmdir()
                except OSError:
                    break
