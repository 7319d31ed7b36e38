"""What a sweep's case results depend on besides its options: the code and the merged data set.

`code_version(engine)` is the package version with a digest of its source and data files (so an
edit of the model, or of the default data, is a new version even without a release), and the
Exudyn version for Exudyn cases. `data_digest(params)` is a digest of the complete parameter
set after merging the user's file into the default data. Both enter every case description
(`cases.case_spec`): a case computed by other code or on other data is never reused.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from functools import lru_cache
from importlib import metadata
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]


@lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 (16 hex digits) of the package's .py and data files, by relative path."""
    h = hashlib.sha256()
    files = sorted(p for p in PACKAGE.rglob("*") if p.suffix in (".py", ".toml") and "__pycache__" not in p.parts)
    for p in files:
        h.update(p.relative_to(PACKAGE).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


@lru_cache(maxsize=4)
def code_version(engine: str | None = None) -> str:
    """'exudyn_drive 0.1.0+<source digest>' (and '; exudyn 1.13.6' for the Exudyn engine)."""
    from .. import __version__

    text = f"exudyn_drive {__version__}+{source_digest()}"
    if engine == "exudyn":
        try:
            text += f"; exudyn {metadata.version('exudyn')}"
        except metadata.PackageNotFoundError:
            text += "; exudyn unknown"
    return text


def data_digest(params) -> str:
    """SHA-256 (16 hex digits) of a complete `DriveParameters` (every value, SI units)."""
    text = json.dumps(dataclasses.asdict(params), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
