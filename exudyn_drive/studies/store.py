"""The files of a sweep: one JSON per finished case, and the CSV tables gathered from them.

``DIR/cases/<id>.json`` holds a case's description (spec), its row and where and how long it
ran. It is written through a temporary file in the same folder and renamed into place
(`files.write_atomic`), so a killed sweep leaves complete case files or none (a stray hidden
temporary file at most, which is ignored). ``DIR/results.csv``: one row per case, every header
'name [unit]'.
"""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from ..files import write_atomic

CASES_DIR = "cases"
RESULTS_CSV = "results.csv"


def case_path(out: Path, cid: str) -> Path:
    return Path(out) / CASES_DIR / f"{cid}.json"


def is_sweep_folder(out: Path) -> bool:
    """An existing folder a sweep wrote (it holds ``cases/``)."""
    return (Path(out) / CASES_DIR).is_dir()


def _same_spec(a, b) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def read_case(path: Path, spec: dict | None = None) -> dict | None:
    """The record of a finished case, or None if absent, unreadable or of another spec."""
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or "row" not in rec:
        return None
    if spec is not None and not _same_spec(rec.get("spec"), spec):
        return None
    return rec


def write_case(path: Path, record: dict) -> Path:
    """Write the case JSON through a temporary file in the same folder."""
    return write_atomic(path, json.dumps(record, indent=1, default=str))


def write_csv(path: Path, rows: list[dict]) -> Path:
    """One row per case; the header is the union of the rows' keys (each 'name [unit]')."""
    keys: list[str] = []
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
