"""Run the short circuit with the Exudyn model: build, sensors, the caller's hook, solve, `RunResult`.

Start state
-----------
The run starts from the matrix model's static state ``model.static_state`` at rest, given to
Exudyn as initial coordinates, not from an Exudyn static solve: the conservative system has a
rigid-body mode (the drive chain rolling as a whole, docs/model.md sect. 8), so the static problem
is singular and fixed only by the side condition psi^T M q = 0, which Exudyn's static solver cannot
impose; and both engines then start from the same state. With the default small-rotation bodies
every Exudyn item is linear in the coordinates, and the static state is an equilibrium of the
Exudyn equations (`static_residual`: 1.1e-11 of the static loads on the default data). With
``stator="rigid"`` (finite rotations) it is not (residual 1.27: the stator turns by 0.0215 rad),
and such a run starts with a spurious transient.

Solver
------
Implicit generalized-alpha (spectral radius 1 by default: no numerical dissipation, the
trapezoidal rule, closest to the exact propagator), Eigen's sparse LU, modified Newton (one
Jacobian, refreshed by Exudyn only if the iteration stalls, e.g. at a mesh regime change), fixed
step h. Explicit solvers diverge on this stiff model (largest |lambda| about 4.7e6 1/s). Every
setting can be changed (`settings.solver_settings`); ``verbose`` shows Exudyn's own output.
"""
from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Callable

import numpy as np

from ..drive.gear import CONTACT
from ..drive.model import DriveModel
from ..errors import DriveInputError, finite_number
from ..results import RunResult
from .events import EventTracker
from .sensors import add_coordinate_record, add_paper_sensors, paper_sensor_signals
from .settings import solver_settings
from .solve_steps import _check_run, _solve, assemble_for_solve, keep_what_holds, solver_statistics
from .system import ExudynDrive, build_exudyn

SOLVER_NAME = "exudyn-generalized-alpha"


def static_residual(drive: ExudynDrive) -> float:
    """|RHS - LHS| of Exudyn's ODE2 equations at the initial state (at rest), relative to the static loads."""
    import exudyn as exu

    solver = exu.MainSolverStatic()
    solver.InitializeSolver(drive.mbs, exu.SimulationSettings())
    solver.ComputeODE2RHS(drive.mbs)
    r = np.asarray(solver.GetSystemResidual())[: drive.mbs.systemData.ODE2Size()]
    return float(np.linalg.norm(r) / np.linalg.norm(drive.model.f_static))


def collect(drive: ExudynDrive) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, q, qd) in paper coordinates from the coordinate record."""
    mbs = drive.mbs
    n = drive.n_ode2
    data = [np.asarray(mbs.GetSensorStoredData(s)) for s, _, _ in drive.sensors]
    nt = min(d.shape[0] for d in data)
    t = data[0][:nt, 0]
    q, qd = np.zeros((n, nt)), np.zeros((n, nt))
    for (s, idx, vel), d in zip(drive.sensors, data):
        (qd if vel else q)[idx, :] = d[:nt, 1:].T
    return t, drive.to_paper(q), drive.to_paper(qd)



def _callers_post_step(mbs):
    """The post-step user function ``before_solve`` set (the event tracker calls it after its own work), or None;
    a symbolic one cannot be chained in Python and is refused."""
    prev = mbs.GetPostStepUserFunction()
    if not prev:
        return None
    if isinstance(prev, dict) and prev.get("type") == "Python" and callable(prev.get("function")):
        return prev["function"]
    raise DriveInputError("before_solve set a post-step user function that is not a Python function; the mesh "
                          "event tracker needs the post-step slot: pass track_events=False to keep it")


def _check_outputs(graphics, solution_file) -> None:
    """graphics: True, False or a positive deformation scale; solution_file: a file name (not a folder, not empty)."""
    if not (isinstance(graphics, bool) or (finite_number(graphics) and graphics > 0)):
        raise DriveInputError(f"graphics = {graphics!r}: expected True, False or a positive deformation scale")
    if solution_file is not None:
        if not isinstance(solution_file, (str, Path)) or not str(solution_file).strip():
            raise DriveInputError(f"solution_file = {solution_file!r}: expected a file name (str or pathlib.Path)")
        if Path(solution_file).is_dir():
            raise DriveInputError(f"solution_file = {str(solution_file)!r}: is a folder, expected a file name")

def run_exudyn(model: DriveModel, mesh: str = "backlash", t_end: float = 0.2, h: float = 1e-5,
               output_step: float = 1e-4, mesh_law: str = "symbolic", creep: str = "linear",
               spectral_radius: float = 1.0, track_events: bool = True, sparse: bool = True,
               q0: np.ndarray | None = None, stator: str = "linear", rings: str = "linear",
               bodies: str = "full", cb_modes=None, before_solve: Callable[[ExudynDrive], None] | None = None,
               simulation_settings=None, verbose: bool = False,
               exudyn_sensor_dir: str | Path | None = None, solution_file: str | Path | None = None,
               graphics: bool | float = False) -> RunResult:
    """Simulate the fault with the Exudyn multibody model; output every ``output_step``.

    mesh, mesh_law, creep, stator, rings, bodies, cb_modes: how the drive is built (`BuildOptions`).
    track_events: locate mesh regime changes after every step (a post-step Python call).
    before_solve: called with the assembled `ExudynDrive` (``.SC``, ``.mbs``, ``.items``) before the
    solve: add sensors, connectors, change settings (``drive.simulation_settings``); the system is
    assembled again after it. simulation_settings: an ``exudyn.SimulationSettings`` as the base and/or
    a dict of its fields, applied last (`settings.solver_settings`). verbose: Exudyn's own solver
    output and progress on stdout. exudyn_sensor_dir: also write Exudyn's sensor files there.
    solution_file: write Exudyn's solution file (binary, coordinates, every output_step) for its
    SolutionViewer. graphics: draw the drive (`graphics.add_graphics`; a number is the deformation scale);
    nothing is drawn during the solve unless a renderer runs.
    The result keeps the system: ``result.drive``; the paper's quantities from Exudyn's own sensors
    are in ``result.exudyn_signals``.
    """
    _check_run(t_end, h, output_step)
    _check_outputs(graphics, solution_file)
    if bodies == "ffrf":  # finite rotations: multibody/ffrf/run.py (spectral radius 0.9 by default there)
        from .ffrf.run import run_ffrf

        return run_ffrf(model, mesh=mesh, t_end=t_end, h=h, output_step=output_step, creep=creep,
                        ffrf_modes=cb_modes, q0=q0, before_solve=before_solve,
                        simulation_settings=simulation_settings, verbose=verbose,
                        exudyn_sensor_dir=exudyn_sensor_dir, solution_file=solution_file, graphics=graphics,
                        **({} if spectral_radius == 1.0 else {"spectral_radius": spectral_radius}))
    wall0 = time.perf_counter()
    cb_kw = {} if cb_modes is None else {"cb_modes": cb_modes}
    drive = build_exudyn(model, q0=q0, mesh=mesh, mesh_law=mesh_law, creep=creep, sparse=sparse, stator=stator,
                         rings=rings, bodies=bodies, **cb_kw)
    add_coordinate_record(drive)
    paper_sensors = add_paper_sensors(drive, exudyn_sensor_dir)
    if graphics is not False:
        from .graphics import add_graphics

        drive.graphics = add_graphics(drive.mbs, model, drive.items, scale=1.0 if graphics is True else float(graphics))
    drive.simulation_settings = solver_settings(t_end, h, output_step, spectral_radius, sparse, verbose,
                                                simulation_settings)
    assemble_for_solve(drive, before_solve, solution_file, output_step)
    t_build = time.perf_counter() - wall0
    tracker = None
    if track_events and mesh == "backlash":
        tracker = EventTracker(drive, q0, then=_callers_post_step(drive.mbs))
        drive.mbs.SetPostStepUserFunction(tracker)
    t_solve0 = time.perf_counter()
    ok, message = _solve(drive, drive.simulation_settings, verbose)
    t_solve = time.perf_counter() - t_solve0
    t, q, qd = collect(drive)
    t, q, qd, ok, message = keep_what_holds(model, t, q, qd, ok, message, mesh == "backlash",
                                            model.law if creep == "nonlinear" else None, t_end, output_step)
    exudyn_signals = {k: v[: t.size] for k, v in paper_sensor_signals(drive, paper_sensors).items()}
    info = {"h": h, "output_step": output_step, "mesh_law": mesh_law if mesh == "backlash" else "linear matrix",
            "creep": creep, "stator": stator, "rings": rings, "spectral_radius": spectral_radius,
            "linear_solver": "EigenSparse" if sparse else "EXUdense", "modified_newton": True, "build_s": t_build,
            "solve_s": t_solve, "n_ode2": drive.n_ode2, "inventory": drive.inventory, "bodies": bodies,
            "build_options": asdict(drive.options),
            **solver_statistics(drive.mbs)}
    if drive.cb_info:
        info["craig_bampton"] = drive.cb_info
    events = None  # without tracking, RunResult counts events from the output samples
    if tracker is not None:
        events = tuple(tracker.events)
        info["first_mesh_opening_step_s"] = next((e.time for e in events if e.before == CONTACT), None)
    return RunResult(model=model, engine="exudyn", mesh=mesh, solver=SOLVER_NAME, t=t, q=q, qd=qd, events=events,
                     events_located="at the solver steps (delta interpolated linearly)",
                     wall_time_s=time.perf_counter() - wall0, complete=ok, message=message, info=info,
                     drive=drive, exudyn_signals=exudyn_signals)
