"""Run a series of cases (speeds, creepages, fault phases) and write them side by side."""
from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Callable, Sequence

from .api import simulate
from .drive.model import DriveModel
from .errors import DriveInputError
from .figures import peaks_figure, series_figure
from .files import write_atomic
from .plots import PAPER_FIGURES
from .results import RunResult

PEAK_SIGNALS = ("gear_mesh_force", "silent_block_B_dynamic_force", "ring_17_packet_dynamic_torsion", "bearing_B2_dynamic_radial_force",
                "disc_clutch_torque", "claw_clutch_torque")


def slug(label: str) -> str:
    """The folder name of a case's label: letters, digits and ``.+-``, the rest as ``_``."""
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", label).strip("_")


def check_labels(labels: Sequence[str]) -> None:
    """Each label a folder of its own inside the series' folder: not empty, not '.' or '..' (that would be the
    folder itself or its parent), and no two labels on the same folder (the second would replace the first)."""
    seen: dict[str, str] = {}
    for lab in labels:
        if not isinstance(lab, str):
            raise DriveInputError(f"series label {lab!r}: expected a string")
        name = slug(lab)
        if name.strip(".") == "":
            raise DriveInputError(f"series label {lab!r}: expected letters or digits (its folder would be "
                                  f"{name or 'the series folder itself'!r})")
        if name in seen:
            raise DriveInputError(f"series labels {seen[name]!r} and {lab!r}: both would be written into the folder "
                                  f"{name!r}; expected labels that differ in letters, digits or .+-")
        seen[name] = lab


def run_series(cases: Sequence[tuple[str, DriveModel]], out: Path, engine: str = "exudyn", mesh: str = "backlash",
               t_end: float = 0.2, progress: Callable[[str], None] | None = print, **options) -> list[RunResult]:
    """Simulate every (label, model); write each into out/<label>/ and the peaks into out/series.csv."""
    cases = list(cases)
    for k, case in enumerate(cases):
        if not (isinstance(case, tuple) and len(case) == 2 and isinstance(case[1], DriveModel)):
            raise DriveInputError(f"series case {k + 1} = {str(case)[:80]}: expected a (label, DriveModel) pair, as "
                                  "from DriveModel.build or paper_case")
    check_labels([lab for lab, _ in cases])
    out = Path(out)
    runs = []
    for k, (lab, model) in enumerate(cases):
        r = simulate(model, engine=engine, mesh=mesh, t_end=t_end, **options)
        r.write(out / slug(lab), overwrite=True, figures=False)
        runs.append(r)
        if progress:
            ev = r.event_summary()["first_mesh_opening_s"]
            progress(f"  [{k + 1}/{len(cases)}] {lab}: first mesh opening "
                     f"{'none' if ev is None else f'{ev:.4f} s'}, {r.wall_time_s:.2f} s")
    return runs


def write_series_table(runs: Sequence[RunResult], labels: Sequence[str], out: Path, key: str,
                       values: Sequence[float], unit: str) -> Path:
    """series.csv: the scanned value, events and the peak |signal| of every case."""
    if not runs or not len(runs) == len(labels) == len(values):
        raise DriveInputError(f"series table: {len(runs)} runs, {len(labels)} labels, {len(values)} values; "
                              "expected as many of each, at least one")
    buf = io.StringIO()
    buf.write(",".join(["case [-]", f"{key} [{unit}]", "first_mesh_opening [s]", "mesh_contact_losses [-]",
                        "back_flank_contacts [-]"] + [f"peak_{s} [{runs[0].signal(s).unit}]" for s in PEAK_SIGNALS]) + "\n")
    for lab, val, r in zip(labels, values, runs):
        ev = r.event_summary()
        first = "" if ev["first_mesh_opening_s"] is None else f"{ev['first_mesh_opening_s']:.6g}"
        peaks = [f"{abs(r.signal(s).values).max():.6g}" for s in PEAK_SIGNALS]
        buf.write(",".join([slug(lab), f"{val:.6g}", first, str(ev["mesh_contact_losses"]),
                            str(ev["back_flank_contacts"])] + peaks) + "\n")
    return write_atomic(Path(out) / "series.csv", buf.getvalue())


def write_series_figures(runs: Sequence[RunResult], labels: Sequence[str], out: Path, key: str,
                         values: Sequence[float], xlabel: str, what: str) -> list[Path]:
    if not runs or not len(runs) == len(labels) == len(values):
        raise DriveInputError(f"series figures: {len(runs)} runs, {len(labels)} labels, {len(values)} values; "
                              "expected as many of each, at least one")
    out = Path(out) / "figures"
    paths = [series_figure(runs, labels, sig, f"{title} — {what}", out / f"{stem}.png")
             for stem, (sig, title) in PAPER_FIGURES.items()]
    paths.append(peaks_figure(values, {s: [abs(r.signal(s).values).max() for r in runs] for s in PEAK_SIGNALS},
                              xlabel, f"Peak loads against {key} — {what}", out / "peaks.png"))
    return paths
