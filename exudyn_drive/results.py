"""The result of one run, whatever the engine: signals, summary, CSV, JSON and figures.

`RunResult.write` writes a run's files as one transaction (`files.transaction`): sensors.csv,
summary.json, figures/*.png and any extra files of the run are staged privately and moved into
place together with manifest.json last; a failure leaves the folder's previous result.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Iterable

import numpy as np

from .analysis.signals import Signal, derived_signals, mesh_events
from .drive.gear import BACK_FLANK, CONTACT, MeshEvent
from .drive.model import DriveModel
from .files import atomic_path, output_transaction

# what a run folder written before manifests existed may hold (removed on --overwrite)
RUN_FIGURE_STEMS = ("fig09_gear_mesh_force", "fig10_silent_block_B_force", "fig11_ring_17_packet_torsion",
                    "fig12_bearing_B2_radial_force", "motor_torque", "mesh_deformation", "creepage")
LEGACY_RUN_FILES = ("sensors.csv", "summary.json") + tuple(f"figures/{s}.png" for s in RUN_FIGURE_STEMS)


def outcome(t: np.ndarray, complete: bool, message: str) -> tuple[bool, str]:
    """(complete, message) of a run: complete only if it computed something, at least one output interval."""
    if complete and np.size(t) < 2:
        return False, f"nothing computed: {np.size(t)} output sample (t_end shorter than the output interval?)"
    return complete, message


class SignalAccess:
    """A run's signals by name and its mesh events, from ``signals``, ``events``, ``t`` and ``events_located``."""

    signals: list[Signal]
    events: tuple[MeshEvent, ...] | None
    events_located: str
    t: np.ndarray

    def signal(self, name: str) -> Signal:
        for s in self.signals:
            if s.name == name:
                return s
        raise KeyError(f"signal {name!r}: expected one of {[s.name for s in self.signals]}")

    def event_summary(self) -> dict:
        if self.events is not None:
            ev = self.events
            first = next((e.time for e in ev if e.before == CONTACT), None)
            return {"first_mesh_opening_s": first,
                    "mesh_contact_losses": sum(e.before == CONTACT for e in ev),
                    "back_flank_contacts": sum(e.after == BACK_FLANK for e in ev),
                    "events_located": self.events_located}
        out = mesh_events(self.t, self.signal("mesh_regime").values)
        out["events_located"] = "at the output samples"
        return out


@dataclass(frozen=True, eq=False)
class RunResult(SignalAccess):
    """Coordinates q, q' (187 x nt) of one simulated fault, with what produced them."""

    model: DriveModel
    engine: str
    mesh: str
    solver: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    events: tuple[MeshEvent, ...] | None = None
    events_located: str = "exactly (root of delta inside the step)"
    modes: int | None = None
    wall_time_s: float = 0.0
    complete: bool = True
    message: str = ""
    info: dict = field(default_factory=dict)
    drive: object | None = None  # Exudyn engine: the ExudynDrive (SC, mbs, items) after the run
    exudyn_signals: dict | None = None  # Exudyn engine: the paper's quantities from Exudyn's own sensors

    def __post_init__(self):
        complete, message = outcome(self.t, self.complete, self.message)
        object.__setattr__(self, "complete", complete)
        object.__setattr__(self, "message", message)

    @cached_property
    def signals(self) -> list[Signal]:
        return derived_signals(self.model, self.t, self.q, self.qd, backlash=self.mesh == "backlash")

    def summary(self) -> dict:
        m = self.model
        peaks = {}
        for s in self.signals:
            if s.name == "mesh_regime":
                continue
            v = s.values
            imax, imin = int(np.argmax(v)), int(np.argmin(v))
            peaks[s.header] = {"max": float(v[imax]), "min": float(v[imin]),
                               "t_max": float(self.t[imax]), "t_min": float(self.t[imin])}
        return {
            "operating_point": {"s0": m.s0, "speed_kmh": m.speed * 3.6, "N0": m.params.operating_point.N0},
            "parameters": m.params.meta.name,
            "engine": self.engine, "solver": self.solver, "mesh": self.mesh, "modes": self.modes,
            "creep": self.info.get("creep", "linear"),
            "t_end_s": float(self.t[-1]), "samples": int(self.t.size),
            "complete": self.complete, "message": self.message,
            **self.event_summary(),
            "static_mesh_deformation_m": m.delta_static,
            "on_falling_branch": m.on_falling_branch,
            "diagnostics": self.diagnostics(),
            **({"exudyn_build": self.info["build_options"]} if "build_options" in self.info else {}),
            "steady_motor_torque_Nm": m.torque.M_steady,
            "peaks": peaks,
            "wall_time_s": self.wall_time_s,
        }

    def diagnostics(self) -> dict:
        """Energy-balance residual (analysis/energy.py) and the solver's statistics."""
        from .analysis.energy import energy_balance

        stats = {k: v for k, v in self.info.items() if isinstance(v, (int, float, str, bool))}
        law = self.model.law if self.info.get("creep") == "nonlinear" else None
        return {**energy_balance(self.model, self.t, self.q, self.qd, self.mesh == "backlash", law),
                "energy_balance_quadrature": "Simpson on the output grid", "solver_statistics": stats}

    def to_pandas(self):
        """The signals as a pandas DataFrame (pandas is optional), columns 'name [unit]'."""
        import pandas as pd

        return pd.DataFrame({"time [s]": self.t, **{s.header: s.values for s in self.signals}})

    # ---- writing ----
    def write(self, out_dir: str | Path, overwrite: bool = False, figures: bool = True,
              extra_files: Iterable[tuple[str | Path, str]] = ()) -> list[Path]:
        """Write sensors.csv, summary.json, figures/*.png (and ``extra_files``) into out_dir, together.

        ``extra_files``: (source path, relative name) of files the run produced elsewhere (e.g.
        Exudyn's sensor files); they are moved into the result. The files land together with
        manifest.json (their sizes and SHA-256) or not at all; the files of the folder's previous
        result that this one does not have are removed; other files in the folder are kept.
        Returns the paths of the files written (the manifest not included).
        """
        summary = json.dumps(self.summary(), indent=2)
        with output_transaction(out_dir, overwrite, replaces=LEGACY_RUN_FILES) as tx:
            self.write_csv(tx.path("sensors.csv"))
            tx.write_text("summary.json", summary)
            if figures:
                self.plot(tx.folder("figures"))
            for source, rel in extra_files:
                tx.add_file(source, rel)
            tx.meta = {"what": "exudyn-drive run", "engine": self.engine, "complete": self.complete,
                       "samples": int(self.t.size)}
        return tx.committed

    def write_csv(self, path: Path) -> Path:
        """sensors.csv: time and every signal, headers 'name [unit]' (streamed to disk, renamed into place)."""
        header = ",".join(["time [s]"] + [s.header for s in self.signals])
        data = np.column_stack([self.t] + [s.values for s in self.signals])
        with atomic_path(Path(path)) as tmp:
            with open(tmp, "w") as f:
                np.savetxt(f, data, delimiter=",", header=header, comments="", fmt="%.10g")
                f.flush()
                os.fsync(f.fileno())
        return Path(path)

    def plot(self, fig_dir: Path, compare: "RunResult | None" = None) -> list[Path]:
        """The Fig. 9-12 quantities (and the motor torque, creepage, mesh deformation) as PNG."""
        from .plots import paper_figures  # matplotlib only when figures are asked for

        return paper_figures(self, Path(fig_dir), compare)
