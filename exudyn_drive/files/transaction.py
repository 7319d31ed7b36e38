"""A result written as a transaction: all its files land together, or the previous result stays.

`output_transaction(folder, overwrite)` yields an `OutputTransaction`; the caller writes every
file of the result into its private staging folder (``folder/.exudyn-drive-stage-<pid>-...``,
inside the output folder, so the final moves are renames on one file system). When the block
ends without an exception the result is committed:

1. ``manifest.json`` (each file's size and SHA-256) is written into the staging folder and
   everything is flushed to disk; a full disk, a quota or any write error fails here, before
   anything in the folder has changed;
2. the previous result (the files of the previous manifest, its manifest first, and any file
   of the same name) is moved aside into ``folder/.exudyn-drive-old-<pid>-...``;
3. the new files are moved into place, the manifest last;
4. the previous result is deleted.

Renames need no new disk space, and steps 2-3 run with SIGINT and SIGTERM held back. If a move
fails, the moves are undone (new files out, previous ones back, its manifest last) and an
`OutputError` says the previous result is unchanged. A SIGKILL or power loss during steps 2-3
(milliseconds) leaves no manifest; the next run into the folder puts the previous result back
(`manifest.restore_previous`). The folder is held with `lock.output_lock` throughout.
"""
from __future__ import annotations

import datetime
import errno
import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from typing import Iterable

from .atomic import OutputError, deferred_interrupts, fsync_dir, reason
from .folder import prepare_output_dir
from .lock import output_lock
from .manifest import MANIFEST, MANIFEST_FORMAT, file_digest, manifest_files
from .names import is_own_name, own_prefix


def _check_name(rel: str) -> str:
    p = PurePosixPath(rel)
    if not rel or p.is_absolute() or ".." in p.parts or str(p) == MANIFEST or any(is_own_name(x) for x in p.parts):
        raise OutputError(f"file name {rel!r}: expected a relative name inside the output folder (not {MANIFEST})")
    return str(p)


class OutputTransaction:
    """The files of one result, written into ``stage`` until `commit` moves them into ``out``."""

    def __init__(self, out: Path, stage: Path, replaces: Iterable[str] = ()):
        self.out, self.stage = out, stage
        self.replaces = set(replaces)  # names of an earlier result to remove even without a manifest
        self.meta: dict = {}  # extra manifest entries (what the result is)
        self.committed: list[Path] = []

    def path(self, rel: str) -> Path:
        """Where to write the file ``rel`` (e.g. 'figures/fig09.png') now; its folder exists."""
        p = self.stage / _check_name(rel)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def folder(self, rel: str) -> Path:
        """A subfolder of the result (e.g. 'figures') to write files into now; it exists."""
        p = self.stage / _check_name(rel)
        p.mkdir(parents=True, exist_ok=True)
        return p

    def write_text(self, rel: str, text: str) -> Path:
        p = self.path(rel)
        with open(p, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        return p

    def add_file(self, source: str | Path, rel: str) -> Path:
        """Move a file produced during the run (e.g. by Exudyn) into the result as ``rel`` (not over a file the
        result already has)."""
        if os.path.lexists(self.stage / _check_name(rel)):
            raise OutputError(f"file name {rel!r}: the result already has a file of that name; expected another")
        p = self.path(rel)
        try:
            os.replace(source, p)
        except OSError:  # another file system: copy, flush, then remove the source
            shutil.copyfile(source, p)
            with open(p, "rb") as f:
                os.fsync(f.fileno())
            os.unlink(source)
        return p

    def names(self) -> list[str]:
        out = []
        for p in self.stage.rglob("*"):
            if (p.is_file() or p.is_symlink()) and not is_own_name(p.name):
                rel = p.relative_to(self.stage).as_posix()
                if rel != MANIFEST:
                    out.append(rel)
        return sorted(out, key=lambda rel: (rel.count("/"), rel))  # the folder's own files first

    def commit(self) -> list[Path]:
        names = self.names()
        files = {}
        for rel in names:
            with open(self.stage / rel, "rb") as f:
                os.fsync(f.fileno())
            files[rel] = file_digest(self.stage / rel)
        manifest = {"format": MANIFEST_FORMAT, "written": datetime.datetime.now().astimezone().isoformat(
            timespec="seconds"), **self.meta, "files": files}
        self.write_text_manifest(json.dumps(manifest, indent=1))
        for d in {(self.stage / rel).parent for rel in names} | {self.stage}:
            fsync_dir(d)
        previous = manifest_files(self.out) or {r for r in self.replaces if (self.out / r).is_file()}
        previous |= {r for r in names if os.path.lexists(self.out / r)}
        aside = [MANIFEST] + sorted(previous - {MANIFEST})
        aside = [r for r in aside if os.path.lexists(self.out / r) and not (self.out / r).is_dir()]
        old = Path(tempfile.mkdtemp(dir=self.out, prefix=own_prefix("old")))
        moved_old: list[str] = []
        moved_new: list[str] = []
        rel = ""
        try:
            with deferred_interrupts():
                try:
                    for rel in aside:
                        _move(self.out / rel, old / rel)
                        moved_old.append(rel)
                    for rel in names + [MANIFEST]:
                        _move(self.stage / rel, self.out / rel)
                        moved_new.append(rel)
                    rel = ""
                    for d in {(self.out / rel).parent for rel in names} | {self.out}:
                        fsync_dir(d)
                except OSError as e:
                    _undo(self.out, self.stage, old, moved_new, moved_old)
                    in_the_way = e.errno in (errno.EEXIST, errno.EISDIR, errno.ENOTDIR, errno.ENOTEMPTY)
                    what = (f"cannot put {rel!r} in place ({reason(e)}"
                            + ("; a file or folder of that name is in the way)" if in_the_way else ")")
                            if rel else f"cannot move the new files into place ({reason(e)})")
                    err = OutputError(f"output folder {str(self.out)!r}: {what}; nothing in the folder was changed")
                    err.final = True
                    raise err from None
            for rel in set(moved_old) - set(names):  # folders the previous result alone used (figures/)
                _remove_empty_parents(self.out, PurePosixPath(rel).parent)
        finally:
            shutil.rmtree(old, ignore_errors=True)
        self.committed = [self.out / rel for rel in names]
        return self.committed

    def write_text_manifest(self, text: str) -> None:
        p = self.stage / MANIFEST
        with open(p, "w") as f:
            f.write(text + "\n")
            f.flush()
            os.fsync(f.fileno())


def _move(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    os.replace(src, dst)


def _undo(out: Path, stage: Path, old: Path, moved_new: list[str], moved_old: list[str]) -> None:
    for rel in reversed(moved_new):
        try:
            os.replace(out / rel, stage / rel)
        except OSError:
            pass
    for rel in reversed(moved_old):  # the previous manifest was moved first: it comes back last
        try:
            (out / rel).parent.mkdir(parents=True, exist_ok=True)
            os.replace(old / rel, out / rel)
        except OSError:
            pass


def _remove_empty_parents(out: Path, rel: PurePosixPath) -> None:
    while str(rel) not in ("", "."):
        try:
            (out / rel).rmdir()
        except OSError:
            return
        rel = rel.parent


@contextmanager
def output_transaction(out_dir: str | Path, overwrite: bool = False, replaces: Iterable[str] = ()):
    """Lock and prepare ``out_dir``, yield an `OutputTransaction`, commit it if the block succeeds.

    ``replaces``: names an earlier result written without a manifest may have (removed as well).
    Any OSError becomes an `OutputError`; on failure the staging folder is removed and the
    folder keeps its previous result.
    """
    with output_lock(out_dir) as folder:
        out = prepare_output_dir(folder, overwrite)
        try:
            stage = Path(tempfile.mkdtemp(dir=out, prefix=own_prefix("stage")))
        except OSError as e:
            raise OutputError(f"output folder {str(out)!r}: not writable ({reason(e)})") from None
        tx = OutputTransaction(out, stage, replaces)
        try:
            yield tx
            tx.commit()
        except OSError as e:
            if getattr(e, "final", False):
                raise
            name = str(getattr(e, "filename", None) or "")
            if name.startswith(str(stage)):
                name = Path(name).relative_to(stage).as_posix()
            what = f"cannot write {name}" if name else "cannot write the result"
            raise OutputError(f"output folder {str(out)!r}: {what} ({reason(e)}); nothing in the folder "
                              "was changed") from None
        finally:
            shutil.rmtree(stage, ignore_errors=True)
