"""One file at a time: written under a private temporary name, flushed to disk, renamed into place.

A killed run never leaves a half-written file where a complete one is expected: the file
appears whole (`os.replace`) or not at all, and its temporary name (`names.own_prefix`) says
which process wrote it, so that only temporaries of dead runs are ever cleaned. Every OSError
while writing becomes an `OutputError` naming the file and the reason.
"""
from __future__ import annotations

import os
import signal
import tempfile
import threading
from contextlib import contextmanager
from pathlib import Path

from ..errors import DriveInputError
from .names import own_prefix

_UMASK = os.umask(0)
os.umask(_UMASK)


class OutputError(DriveInputError, OSError):
    """An output folder or file that cannot be used or written; the message names it and says why.

    A `DriveInputError` (the command line prints its one line and exits with status 2) and an
    OSError (what a caller catching file errors expects).
    """

    def __str__(self) -> str:  # the message, not OSError's "[Errno N] reason: file" once errno is set
        return str(self.args[0]) if self.args else super().__str__()


def reason(e: OSError) -> str:
    """The operating system's words for an OSError ('No space left on device')."""
    return e.strerror or str(e) or type(e).__name__


def write_failure(path: Path, e: OSError) -> OutputError:
    """The `OutputError` of a failed write of ``path`` (``filename`` and ``strerror`` kept for callers)."""
    err = OutputError(f"cannot write {str(path)!r}: {reason(e)}")
    err.filename, err.strerror, err.errno = str(path), reason(e), e.errno
    return err


@contextmanager
def deferred_interrupts():
    """Hold SIGINT and SIGTERM back for a short block (delivered when it ends); main thread only."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def fsync_dir(folder: Path) -> None:
    """Make the renames in ``folder`` durable (a no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it into place when the block succeeds.

    The temporary file is removed on any failure; an OSError becomes an `OutputError`.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=own_prefix("tmp"), suffix=f"-{path.name}")
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the permissions of a normal one
    except OSError as e:
        raise write_failure(path, e) from None
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError) and not isinstance(e, OutputError):
            raise write_failure(path, e) from None
        raise


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file (on disk before it becomes visible)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())  # on disk before the rename makes it visible
    return Path(path)


def save_figure_atomic(fig, path: Path) -> Path:
    """Save a matplotlib figure through a temporary file."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
    return Path(path)
