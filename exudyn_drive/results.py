"""The result of one run, whatever the engine: signals, summary, CSV, JSON and figures.

Files are written through `files` (temporary name, then renamed into place).
"""
from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .analysis.signals import Signal, derived_signals, mesh_events
from .drive.gear import BACK_FLANK, CONTACT, MeshEvent
from .drive.model import DriveModel
from .files import deferred_interrupts, prepare_output_dir, write_atomic



@dataclass(frozen=True, eq=False)
class RunResult:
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

    @cached_property
    def signals(self) -> list[Signal]:
        return derived_signals(self.model, self.t, self.q, self.qd, backlash=self.mesh == "backlash")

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
    def write(self, out_dir: str | Path, overwrite: bool = False, figures: bool = True) -> list[Path]:
        """Write sensors.csv, summary.json and figures/*.png into out_dir; returns the paths."""
        out = prepare_output_dir(out_dir, overwrite)
        summary = json.dumps(self.summary(), indent=2)
        with deferred_interrupts():  # sensors.csv and summary.json land together or not at all
            written = [self.write_csv(out / "sensors.csv"), write_atomic(out / "summary.json", summary)]
        if figures:
            written += self.plot(out / "figures")
        return written

    def write_csv(self, path: Path) -> Path:
        header = ",".join(["time [s]"] + [s.header for s in self.signals])
        data = np.column_stack([self.t] + [s.values for s in self.signals])
        buf = io.StringIO()
        np.savetxt(buf, data, delimiter=",", header=header, comments="", fmt="%.10g")
        return write_atomic(path, buf.getvalue())

    def plot(self, fig_dir: Path, compare: "RunResult | None" = None) -> list[Path]:
        """The Fig. 9-12 quantities (and the motor torque, creepage, mesh deformation) as PNG."""
        from .plots import paper_figures  # matplotlib only when figures are asked for

        return paper_figures(self, Path(fig_dir), compare)
