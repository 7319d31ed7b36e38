"""The result of one run, whatever the engine: signals, summary, CSV, JSON and figures.

Every file is written to a temporary name in the target folder and renamed into place, so a
killed run never leaves a half-written file where a complete one is expected.
"""
from __future__ import annotations

import json
import os
import signal
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .analysis.signals import Signal, derived_signals, mesh_events
from .drive.gear import BACK_FLANK, CONTACT
from .drive.model import DriveModel
from .reference.trajectory import MeshEvent

PAPER_FIGURES = {
    "fig09_gear_mesh_force": ("gear_mesh_force", "Fig. 9: force transmitted by the gear mesh"),
    "fig10_silent_block_B_force": ("silent_block_B_force", "Fig. 10: dynamic force transmitted by silent block B"),
    "fig11_ring_17_packet_torsion": ("ring_17_packet_torsion",
                                     "Fig. 11: dynamic torsion of the ring 17 / packet coupling"),
    "fig12_bearing_B2_radial_force": ("bearing_B2_radial_force", "Fig. 12: dynamic radial force of bearing B2"),
}


_UMASK = os.umask(0)
os.umask(_UMASK)
TMP_PREFIX = ".tmp-"  # temporary files of an unfinished write; a later run in the folder removes them


class OutputError(Exception):
    """The output folder cannot be used; the message names it and says why."""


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
            written = [self.write_csv(out / "sensors.csv"), _write_atomic(out / "summary.json", summary)]
        if figures:
            written += self.plot(out / "figures")
        return written

    def write_csv(self, path: Path) -> Path:
        header = ",".join(["time [s]"] + [s.header for s in self.signals])
        data = np.column_stack([self.t] + [s.values for s in self.signals])
        import io

        buf = io.StringIO()
        np.savetxt(buf, data, delimiter=",", header=header, comments="", fmt="%.10g")
        return _write_atomic(path, buf.getvalue())

    def plot(self, fig_dir: Path, compare: "RunResult | None" = None) -> list[Path]:
        """The Fig. 9-12 quantities (and the motor torque, creepage, mesh deformation) as PNG."""
        from . import plots

        return plots.paper_figures(self, Path(fig_dir), compare)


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


def _write_atomic(path: Path, text: str) -> Path:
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
