"""The files of a sweep: one JSON per computed case, with its checksum, and the CSV tables.

``DIR/cases/<id>.json`` holds a case's description (spec), its row, whether it is complete
(and if not, why), where and how long it ran, and ``sha256``: the SHA-256 of the rest of the
record in canonical JSON. It is written through a temporary file in the same folder and renamed
into place (`files.write_atomic`), so a killed sweep leaves complete case files or none (a
stray hidden temporary file at most, which is ignored and, once its process is dead, removed).
A case file whose checksum does not match (edited, truncated, or written by an older version
without one) is not trusted: the case is computed again. ``DIR/results.csv``: one row per
stored case, every header 'name [unit]', the header present even when there is no row.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import stat
from pathlib import Path

from ..files import write_atomic

CASES_DIR = "cases"
RESULTS_CSV = "results.csv"


def case_path(out: Path, cid: str) -> Path:
    return Path(out) / CASES_DIR / f"{cid}.json"


def is_sweep_folder(out: Path) -> bool:
    """An existing folder a sweep wrote (it holds ``cases/``)."""
    return (Path(out) / CASES_DIR).is_dir()


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, default=str)


def record_checksum(record: dict) -> str:
    """SHA-256 of a case record without its ``sha256`` entry (canonical JSON)."""
    return hashlib.sha256(_canonical({k: v for k, v in record.items() if k != "sha256"}).encode()).hexdigest()


def not_a_file(path: Path) -> bool:
    """Whether something other than a regular file (a folder, a pipe) is where a case file belongs."""
    try:
        return not stat.S_ISREG(os.stat(path).st_mode)
    except FileNotFoundError:
        return False


def load_case(path: Path, spec: dict | None = None) -> tuple[dict | None, str]:
    """(record, "") of a stored case, or (None, why): "absent", "not a file" (a folder or a pipe: never opened,
    a pipe would block), "unreadable", "checksum", "other spec"."""
    try:
        if not_a_file(path):
            return None, "not a file"
        text = path.read_text()
    except FileNotFoundError:
        return None, "absent"
    except OSError:
        return None, "unreadable"
    try:
        rec = json.loads(text)
    except ValueError:
        return None, "unreadable"
    if not isinstance(rec, dict) or "row" not in rec or not isinstance(rec.get("row"), dict):
        return None, "unreadable"
    if rec.get("sha256") != record_checksum(rec):
        return None, "checksum"
    if spec is not None and _canonical(rec.get("spec")) != _canonical(spec):
        return None, "other spec"
    return rec, ""


def read_case(path: Path, spec: dict | None = None) -> dict | None:
    """The record of a stored case, or None if absent, unreadable, failing its checksum or of another spec."""
    return load_case(path, spec)[0]


def write_case(path: Path, record: dict) -> Path:
    """Write the case JSON (with its checksum) through a temporary file in the same folder."""
    rec = {k: v for k, v in record.items() if k != "sha256"}
    rec = json.loads(_canonical(rec))  # what a reader will parse: the checksum is over exactly that
    rec["sha256"] = record_checksum(rec)
    return write_atomic(path, json.dumps(rec, indent=1, default=str))


def write_csv(path: Path, rows: list[dict], columns=()) -> Path:
    """One row per case; the header is ``columns`` then the rest of the rows' keys (each 'name [unit]')."""
    keys: list[str] = list(dict.fromkeys(columns))
    for r in rows:
        keys += [k for k in r if k not in keys]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in rows:
        w.writerow(["" if r.get(k) is None else (format(r[k], ".12g") if isinstance(r[k], float) else r[k])
                    for k in keys])
    return write_atomic(path, buf.getvalue())


def read_csv(path: str | Path) -> list[dict]:
    """The rows of a results CSV, numbers as floats."""
    out = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            row = {}
            for k, v in r.items():
                try:
                    row[k] = float(v) if v != "" else None
                except ValueError:
                    row[k] = v
            out.append(row)
    return out
