"""The names of the package's own files in an output folder, and the cleaning of dead runs' leftovers.

Every temporary file or folder the package makes is named

    .exudyn-drive-<kind>-<pid>-<host>-<random>...

(kind ``tmp`` a file being written, ``stage`` a run's staging folder, ``old`` the previous
result during the final moves; ``pid`` the writing process, ``host`` 8 hex digits of a hash of
the machine's name). No user would choose such a name, and it says who wrote it: only the
leftovers of processes of this machine that are no longer alive are ever removed, never a
user's file and never the files of a live run (on this or another machine).
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import socket
from functools import lru_cache
from pathlib import Path

PREFIX = ".exudyn-drive-"
TMP_PREFIX = PREFIX + "tmp-"  # a file being written (its kind's prefix, without pid and host)
LOCK_NAME = PREFIX[:-1] + ".lock"  # .exudyn-drive.lock: the output folder's lock file
KINDS = ("tmp", "stage", "old")
_OWN = re.compile(r"^\.exudyn-drive-(tmp|stage|old)-(\d+)-([0-9a-f]{8})-")


@lru_cache(maxsize=1)
def host_id() -> str:
    """8 hex digits naming this machine in temporary names."""
    return hashlib.sha1(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:8]


def own_prefix(kind: str) -> str:
    """The name prefix of this process's temporaries of ``kind`` ('tmp', 'stage', 'old')."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: expected one of {KINDS}")
    return f"{PREFIX}{kind}-{os.getpid()}-{host_id()}-"


def is_own_name(name: str) -> bool:
    """A name of the package's own (lock file or temporary of any process)."""
    return name == LOCK_NAME or _OWN.match(name) is not None


def pid_alive(pid: int) -> bool:
    """Whether a process of this id exists on this machine (one owned by another user counts)."""
    if pid <= 0:
        return True  # never a real writer: do not touch
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def dead_leftover(name: str) -> str | None:
    """The kind of a temporary of a dead process of this machine, or None (not ours, alive, elsewhere)."""
    m = _OWN.match(name)
    if m is None or m.group(3) != host_id():
        return None
    pid = int(m.group(2))
    if pid == os.getpid() or pid_alive(pid):
        return None
    return m.group(1)


def clean_dead_leftovers(folder: Path, restore=None) -> list[Path]:
    """Remove the temporaries of dead runs in ``folder`` and its direct subfolders; the paths removed.

    ``restore(old_folder)`` is called first for an ``old`` folder (the previous result moved
    aside by a run killed during its final moves), so the caller can put it back.
    """
    folder = Path(folder)
    removed: list[Path] = []
    try:
        top = list(os.scandir(folder))
    except OSError:
        return removed
    places = [folder] + [Path(e.path) for e in top if e.is_dir(follow_symlinks=False) and not is_own_name(e.name)]
    for place in places:
        try:
            entries = list(os.scandir(place)) if place != folder else top
        except OSError:
            continue
        for e in entries:
            kind = dead_leftover(e.name)
            if kind is None:
                continue
            p = Path(e.path)
            try:
                if kind == "old" and restore is not None and place == folder:
                    restore(p)
                if e.is_dir(follow_symlinks=False):
                    shutil.rmtree(p, ignore_errors=True)
                elif p.exists() or p.is_symlink():
                    p.unlink()
                removed.append(p)
            except OSError:
                continue  # cleaning is best effort; a later run tries again
    return removed
