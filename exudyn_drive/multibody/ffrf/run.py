"""Run the short circuit on the finite-rotation drive: build in steady rolling, sensors, solve, `RunResult`.

Solver: implicit generalized-alpha with spectral radius 0.9 (1.0, no numerical dissipation, is
unstable on spinning FFRF bodies), modified Newton with the Jacobian kept while it converges, a
dense LU (the modal blocks are dense), fixed step h. The frame of every spinning body turns by
Omega h per step, so the kept Jacobian goes stale and each step needs several Newton iterations
(docs/ffrf.md: cost).
"""
from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Callable

import numpy as np

from ...drive.gear import CONTACT, GAP, MeshEvent, mesh_regime
from ...drive.model import DriveModel
from ...drive.ops import SCALAR
from ...results import RunResult
from ..options import BuildOptions
from ..settings import default_settings
from ..solve_steps import _check_run, _solve, assemble_for_solve, keep_what_holds, solver_statistics
from .options import SPECTRAL_RADIUS
from .solver_settings import settings
from .sensors import add_coordinate_record, add_paper_sensors, paper_sensor_signals, recorded_states, speed_signals
from .system import build_ffrf

SOLVER_NAME = "exudyn-generalized-alpha (FFRF, finite rotations)"


def events_from_record(rec: np.ndarray, u_G: float) -> list[MeshEvent]:
    """Mesh regime changes from the per-step (t, delta) record, times interpolated linearly in the step
    (a step from contact to the back flank crosses both boundaries, in order)."""
    out: list[MeshEvent] = []
    if rec.shape[0] < 2:
        return out
    t, d = rec[:, 0], rec[:, 1]
    r = np.array([int(mesh_regime(float(x), u_G, SCALAR)) for x in d])
    for k in np.nonzero(r[1:] != r[:-1])[0]:
        a, b = int(r[k]), int(r[k + 1])
        if abs(a - b) == 2:
            steps = [(0.0, a, GAP), (-u_G, GAP, b)] if a == CONTACT else [(-u_G, a, GAP), (0.0, GAP, b)]
        else:
            steps = [(0.0 if CONTACT in (a, b) else -u_G, a, b)]
        for thr, x, y in steps:
            w = 0.0 if d[k + 1] == d[k] else (thr - d[k]) / (d[k + 1] - d[k])
            out.append(MeshEvent(float(t[k] + w * (t[k + 1] - t[k])), x, y))
    return out


def run_ffrf(model: DriveModel, mesh: str = "backlash", t_end: float = 0.2, h: float = 1e-5,
             output_step: float = 1e-4, creep: str = "linear", ffrf_modes=None,
             fault: bool = True, torque_scale: float = 1.0, spectral_radius: float = SPECTRAL_RADIUS,
             q0: np.ndarray | None = None, before_solve: Callable | None = None, simulation_settings=None,
             verbose: bool = False, exudyn_sensor_dir: str | Path | None = None, solution_file=None,
             graphics: bool | float = False, load_jacobians: bool = True) -> RunResult:
    """The fault on the finite-rotation drive (``bodies="ffrf"``): steady rolling (its relative equilibrium), then the torque
    of eq. (33)-(34) from t = 0 (``fault=False``: steady rolling on; ``torque_scale``: the torque's change
    scaled, for the small-amplitude check). Output every ``output_step``; q, qd in paper coordinates."""
    _check_run(t_end, h, output_step)
    wall0 = time.perf_counter()
    opt = BuildOptions(mesh=mesh, creep=creep, bodies="ffrf", ffrf_modes=ffrf_modes)
    drive = build_ffrf(model, opt, q0=q0, fault=fault, torque_scale=torque_scale, h=h,
                       spectral_radius=spectral_radius, load_jacobians=load_jacobians)
    t_started = time.perf_counter()
    add_coordinate_record(drive)
    paper = add_paper_sensors(drive, exudyn_sensor_dir)
    if graphics is not False:
        from .graphics import add_ffrf_graphics

        drive.graphics = add_ffrf_graphics(drive, scale=1.0 if graphics is True else float(graphics))
    base = simulation_settings if not isinstance(simulation_settings, dict) else None
    drive.simulation_settings = settings(t_end, h, output_step, drive.t_fault, spectral_radius, verbose,
                                         simulation_settings if isinstance(simulation_settings, dict) else None)
    if base is not None:
        drive.simulation_settings = default_settings(t_end, h, output_step, base=base)
        drive.simulation_settings.timeIntegration.startTime = drive.t_fault
        drive.simulation_settings.timeIntegration.endTime = drive.t_fault + t_end
    assemble_for_solve(drive, before_solve, solution_file, output_step)
    t_build = time.perf_counter() - wall0
    drive.hub.record.clear()
    t0 = time.perf_counter()
    ok, message = _solve(drive, drive.simulation_settings, verbose)
    t_solve = time.perf_counter() - t0
    t, states = recorded_states(drive)
    t = t - drive.t_fault
    q, qd = drive.paper_state(t, states)
    # the energy criterion of the other engines on the paper coordinates (the deviation from rolling)
    t, q, qd, ok, message = keep_what_holds(model, t, q, qd, ok, message, mesh == "backlash",
                                            model.law if creep == "nonlinear" else None, t_end, output_step)
    signals = {k: v[: t.size] for k, v in paper_sensor_signals(drive, paper, t).items()}
    signals.update(speed_signals(drive, q, qd))
    rec = drive.hub.recorded()
    rec[:, 0] -= drive.t_fault
    events = tuple(events_from_record(rec, model.mesh.u_G)) if mesh == "backlash" else None
    info = {"h": h, "output_step": output_step, "mesh_law": "geometric (Python loads)" if mesh == "backlash"
            else "geometric, linear spring", "creep": creep, "spectral_radius": spectral_radius,
            "linear_solver": "EXUdense", "modified_newton": True, "build_s": t_build,
            "start_build_s": t_started - wall0, "solve_s": t_solve, "n_ode2": drive.n_ode2,
            "inventory": drive.inventory, "bodies": "ffrf", "build_options": asdict(opt),
            "ffrf": {"modes": {k: fb.modes.n_modes for k, fb in drive.bodies.items()},
                     "static_modes": {k: fb.modes.n_modes - fb.modes.n_normal for k, fb in drive.bodies.items()},
                     "highest_mode_hz": {k: float(fb.modes.frequencies_hz[-1]) for k, fb in drive.bodies.items()},
                     "spins_rad_s": {"rotor": drive.omega_R, "wheelset": drive.omega_W},
                     "start": drive.start, "torque_scale": torque_scale, "fault": fault},
            **solver_statistics(drive.mbs)}
    if events is not None:
        info["first_mesh_opening_step_s"] = next((e.time for e in events if e.before == CONTACT), None)
    return RunResult(model=model, engine="exudyn", mesh=mesh, solver=SOLVER_NAME, t=t, q=q, qd=qd, events=events,
                     events_located="at the solver steps (delta interpolated linearly)",
                     wall_time_s=time.perf_counter() - wall0, complete=ok, message=message, info=info,
                     drive=drive, exudyn_signals=signals)
