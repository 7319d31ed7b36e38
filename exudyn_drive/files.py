"""Files the package writes: every file lands complete or not at all.

A file is written to a temporary name in its target folder (prefix ``TMP_PREFIX``), flushed to
disk and renamed into place (`os.replace`), so a killed run never leaves a half-written file where
a complete one is expected.
"""
from __future__ import annotations

import os
import signal
import tempfile
import threading
from contextlib import contextmanager
from pathlib import Path

from .errors import DriveInputError

_UMASK = os.umask(0)
os.umask(_UMASK)
TMP_PREFIX = ".tmp-"  # temporary files of an unfinished write; a later run in the folder removes them


class OutputError(DriveInputError):
    """The output folder cannot be used; the message names it and says why."""


def prepare_output_dir(out_dir: str | Path, overwrite: bool) -> Path:
    """Create out_dir, or accept an existing one with --overwrite; fail with a clear message."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError(f"output folder {str(out)!r}: exists and is not a folder")
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise OutputError(f"output folder {str(out)!r}: exists and is not empty; pass --overwrite to replace "
                          "its files")
    try:
        out.mkdir(parents=True, exist_ok=True)
        for stale in out.rglob(f"{TMP_PREFIX}*"):  # left by a killed run
            stale.unlink()
        probe = tempfile.NamedTemporaryFile(dir=out, prefix=f"{TMP_PREFIX}write-test-", delete=True)
        probe.close()
    except OSError as e:
        raise OutputError(f"output folder {str(out)!r}: not writable ({e.strerror or e})") from None
    return out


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


@contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it into place when the block succeeds."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f"{TMP_PREFIX}{path.stem}.", suffix=path.suffix or ".tmp")
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the permissions of a normal one
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file (on disk before it becomes visible)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())  # on disk before the rename makes it visible
    return path


def save_figure_atomic(fig, path: Path) -> Path:
    """Save a matplotlib figure through a temporary file."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path
