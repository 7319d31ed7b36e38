"""The manifest of an output folder: which files form its complete result, with their sizes and SHA-256.

``manifest.json`` is moved into place last, after every file it lists (`transaction`). A folder
holds a complete result exactly when its manifest is there and every listed file has the listed
size and checksum (`verify_output`); readers should trust nothing else.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from .atomic import OutputError, fsync_dir, reason

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "exudyn-drive output 1"


def file_digest(path: Path) -> dict:
    """{"bytes": size, "sha256": hex digest} of a file."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
            size += len(chunk)
    return {"bytes": size, "sha256": h.hexdigest()}


def _read(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(data, dict) and data.get("format") == MANIFEST_FORMAT and isinstance(data.get("files"), dict)):
        return None
    return data


def manifest_files(folder: Path) -> set[str]:
    """The relative names the folder's manifest lists (unverified; empty without a manifest)."""
    data = _read(Path(folder) / MANIFEST)
    return set(data["files"]) if data else set()


def verify_output(folder: str | Path) -> dict:
    """The manifest of a complete result in ``folder``; `OutputError` saying what is missing or differs."""
    folder = Path(folder)
    data = _read(folder / MANIFEST)
    if data is None:
        raise OutputError(f"output folder {str(folder)!r}: no complete result ({MANIFEST} missing or unreadable)")
    for rel, want in data["files"].items():
        p = folder / rel
        try:
            got = file_digest(p)
        except OSError as e:
            raise OutputError(f"output folder {str(folder)!r}: {rel} listed in {MANIFEST} but unreadable "
                              f"({reason(e)})") from None
        if got != {"bytes": want.get("bytes"), "sha256": want.get("sha256")}:
            raise OutputError(f"output folder {str(folder)!r}: {rel} differs from {MANIFEST} "
                              f"({got['bytes']} bytes, expected {want.get('bytes')})")
    return data


def restore_previous(old: Path) -> None:
    """Put back the previous result a run killed during its final moves had moved aside into ``old``.

    Only when the folder has no manifest (the new result was not committed) and ``old`` holds
    the previous one's; files of the unfinished result that the previous one does not have stay,
    unlisted by any manifest.
    """
    folder = old.parent
    if (folder / MANIFEST).exists() or not (old / MANIFEST).is_file():
        return
    names = sorted(str(p.relative_to(old)) for p in old.rglob("*") if p.is_file() and p.name != MANIFEST)
    for rel in names + [MANIFEST]:
        target = folder / rel
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(old / rel, target)
        except OSError:
            return  # best effort: the manifest is moved last, so a partial restore claims nothing
    fsync_dir(folder)
