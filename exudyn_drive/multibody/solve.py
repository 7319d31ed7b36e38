"""Run the short circuit with the Exudyn model: sensors, solver settings, `RunResult`.

Start state
-----------
The run starts from the matrix model's static state ``model.static_state`` at rest, given to
Exudyn as initial coordinates, not from an Exudyn static solve:

* the conservative system has a rigid-body mode (the drive chain rolling as a whole, docs/model.md
  sect. 8): the static problem is singular and its solution is fixed only by the side condition
  psi^T M q = 0, which Exudyn's static solver cannot impose;
* both engines then start from the same state, so their responses compare without a start
  offset.

With the default small-rotation bodies every Exudyn item is linear in the coordinates, and the
matrix model's static state is an equilibrium of the Exudyn equations (`static_residual`: 1.1e-11
of the static loads on the default data). With ``stator="rigid"`` (finite rotations) it is not
(residual 1.27: the stator turns by 0.0215 rad, see `build`), and such a run starts with a
spurious transient.

Solver
------
Implicit generalized-alpha (spectral radius 1 by default: no numerical dissipation, the
trapezoidal rule, closest to the exact propagator; any value in [0, 1] can be given), Eigen's
sparse LU, modified Newton (one Jacobian, refreshed by Exudyn only if the iteration stalls, e.g.
at a mesh regime change), fixed step h. Explicit solvers diverge on this stiff model (largest
|lambda| about 4.7e6 1/s). The solver's console output is suppressed.
"""
from __future__ import annotations

import contextlib
import io
import time
import warnings

import numpy as np

from ..drive.gear import BACK_FLANK, CONTACT, GAP, MeshEvent
from ..drive.model import DriveModel
from ..errors import DriveInputError
from ..results import RunResult
from .system import ExudynDrive, build_exudyn

SOLVER_NAME = "exudyn-generalized-alpha"


def add_sensors(drive: ExudynDrive) -> list:
    """Coordinates and velocities of every ODE2 coordinate, stored internally.

    One `SensorBody` per FE body (all its nodes' coordinates at once; with Craig-Bampton bodies its
    boundary nodes and modal coordinates), one `SensorNode` for every node not in an FE body
    (rings, gearbox wheel, stator, the mesh coordinate). Needs a new Assemble() afterwards.
    """
    import exudyn as exu
    import exudyn.itemInterface as eii

    mbs = drive.mbs
    out = []
    in_body = set()
    for body in drive.model.bodies:
        obj = drive.items.objects[body.name]
        idx = np.asarray(mbs.systemData.GetObjectLTGODE2(obj), dtype=int)  # the body's coordinates, in order
        in_body |= set(body.nodes)
        for vel, ovt in ((False, exu.OutputVariableType.Coordinates), (True, exu.OutputVariableType.Coordinates_t)):
            s = mbs.AddSensor(eii.SensorBody(bodyNumber=obj, outputVariableType=ovt, storeInternal=True,
                                             writeToFile=False))
            out.append((s, idx, vel))
    extra = [(n, drive.items.nodes[n]) for n in range(1, 33) if n not in in_body]
    if "mesh_deformation" in drive.items.nodes:
        extra.append(("mesh_deformation", drive.items.nodes["mesh_deformation"]))
    for n, ni in extra:
        size = 1 if n in (19, "mesh_deformation") else 6
        idx = mbs.GetNodeODE2Index(ni) + np.arange(size)
        for vel, ovt in ((False, exu.OutputVariableType.Coordinates), (True, exu.OutputVariableType.Coordinates_t)):
            s = mbs.AddSensor(eii.SensorNode(nodeNumber=ni, outputVariableType=ovt, storeInternal=True,
                                             writeToFile=False))
            out.append((s, idx, vel))
    drive.sensors = out
    mbs.Assemble()
    return out


def simulation_settings(t_end: float, h: float, output_step: float, spectral_radius: float = 1.0,
                        sparse: bool = True, modified_newton: bool = True):
    import exudyn as exu

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        sim = exu.SimulationSettings()
        ti = sim.timeIntegration
        ti.endTime = float(t_end)
        ti.numberOfSteps = int(round(t_end / h))
        ti.verboseMode = 0
        ti.stepInformation = 0
        ti.adaptiveStep = False  # a fixed step, as the comparison with the reference needs
        ti.newton.useModifiedNewton = modified_newton
        ti.newton.relativeTolerance = 1e-10
        ti.newton.absoluteTolerance = 1e-10
        ti.generalizedAlpha.spectralRadius = float(spectral_radius)
        ti.generalizedAlpha.computeInitialAccelerations = True
        sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse if sparse else exu.LinearSolverType.EXUdense
        sim.solution.file.write = False
        sim.solution.sensors.writePeriod = float(output_step)
        sim.show.statistics = False
        sim.show.computationTime = False
        sim.show.globalTimers = False
        sim.parallel.numberOfThreads = 1
    return sim


class _EventTracker:
    """Mesh regime after every step (post-step user function): event times to a fraction of h."""

    def __init__(self, drive: ExudynDrive, q0: np.ndarray | None = None):
        m = drive.model
        self.c = drive.mesh_vector  # delta = c^T R q_exu (zero on auxiliaries)
        self.mesh = m.mesh
        self.events: list[MeshEvent] = []
        self.t_prev, self.d_prev = 0.0, float(m.mesh.c_G @ (m.static_state if q0 is None else q0))
        self.r_prev = int(m.mesh.regime(self.d_prev))

    def __call__(self, mbs, t):
        d = float(self.c @ mbs.systemData.GetODE2Coordinates())
        r = int(self.mesh.regime(d))
        if r != self.r_prev:
            u = self.mesh.u_G
            thr = 0.0 if {r, self.r_prev} <= {CONTACT, GAP} or CONTACT in (r, self.r_prev) else -u
            if {r, self.r_prev} == {CONTACT, BACK_FLANK}:  # both boundaries in one step
                for th, a, b in ((0.0, self.r_prev, GAP), (-u, GAP, r)) if self.r_prev == CONTACT else \
                        ((-u, self.r_prev, GAP), (0.0, GAP, r)):
                    self.events.append(MeshEvent(self._interp(t, d, th), a, b))
            else:
                self.events.append(MeshEvent(self._interp(t, d, thr), self.r_prev, r))
        self.t_prev, self.d_prev, self.r_prev = t, d, r
        return True

    def _interp(self, t, d, thr):
        if d == self.d_prev:
            return t
        return self.t_prev + (thr - self.d_prev) / (d - self.d_prev) * (t - self.t_prev)


def solver_statistics(mbs) -> dict:
    """What the dynamic solver reports after a run (steps, Newton iterations, Jacobians)."""
    out = {}
    solver = mbs.sys.get("dynamicSolver") if hasattr(mbs, "sys") else None
    if solver is None:
        return out
    it = solver.it
    for key in ("currentStepIndex", "newtonStepsCount", "newtonJacobiCount", "rejectedModifiedNewtonSteps",
                "discontinuousIterationsCount"):
        if hasattr(it, key):
            out[key] = int(getattr(it, key))
    try:
        timer = solver.timer
        out["solver_total_s"] = float(timer.total)
        for key in ("factorization", "newtonIncrement", "ODE2RHS", "jacobianODE2", "massMatrix", "python",
                    "writeSolution", "postNewton", "errorEstimator", "integrationFormula", "overhead"):
            if hasattr(timer, key):
                out[f"timer_{key}_s"] = float(getattr(timer, key))
    except Exception:  # timers are optional diagnostics
        pass
    return out


def static_residual(drive: ExudynDrive) -> float:
    """|RHS - LHS| of Exudyn's ODE2 equations at the initial state (at rest), relative to the static loads."""
    import exudyn as exu

    solver = exu.MainSolverStatic()
    sim = exu.SimulationSettings()
    solver.InitializeSolver(drive.mbs, sim)
    solver.ComputeODE2RHS(drive.mbs)
    r = np.asarray(solver.GetSystemResidual())[: drive.mbs.systemData.ODE2Size()]
    scale = np.linalg.norm(drive.model.f_static)
    return float(np.linalg.norm(r) / scale)


def collect(drive: ExudynDrive, t_expected: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, q, qd) in paper coordinates from the stored sensors."""
    mbs = drive.mbs
    n = drive.n_ode2
    data = [np.asarray(mbs.GetSensorStoredData(s)) for s, _, _ in drive.sensors]
    nt = min(d.shape[0] for d in data)
    t = data[0][:nt, 0]
    q = np.zeros((n, nt))
    qd = np.zeros((n, nt))
    for (s, idx, vel), d in zip(drive.sensors, data):
        (qd if vel else q)[idx, :] = d[:nt, 1:].T
    return t, drive.to_paper(q), drive.to_paper(qd)


def run_exudyn(model: DriveModel, mesh: str = "backlash", t_end: float = 0.2, h: float = 1e-5,
               output_step: float = 1e-4, mesh_law: str = "symbolic", creep: str = "linear",
               spectral_radius: float = 1.0, track_events: bool = True, sparse: bool = True,
               q0: np.ndarray | None = None, stator: str = "linear", rings: str = "linear",
               bodies: str = "full", cb_modes=None) -> RunResult:
    """Simulate the fault with the Exudyn multibody model; output every ``output_step``.

    mesh: "backlash" (three-regime law) or "linear"; mesh_law: "symbolic" (compiled scalar law
    on an auxiliary coordinate, fast) or "python" (Python force and Jacobian user functions);
    creep: "linear" (eq. 22, damping matrix) or "nonlinear" (full mu(s, v) of model.law).
    track_events: locate mesh regime changes after every step (a post-step Python call).
    stator, rings: "linear" (default: small-rotation rigid bodies, a 6 x 6 rigid mass matrix on a
    NodeRigidBodyRxyz, as in the paper's linear model) or "rigid" (`ObjectRigidBody`: finite
    rotations, geometrically nonlinear; see `build` and the validation diagnostics).
    bodies: "full" (default) or "craig_bampton" (coupling nodes physical, the interior of each
    flexible body as ``cb_modes`` fixed-interface modes: int, dict body name -> int, or None for
    `build.CB_MODES_DEFAULT`); q and qd are still the 187 paper coordinates (interior nodes rebuilt
    with the reduction's T).
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise DriveInputError(f"t_end = {t_end}: expected a positive duration in s")
    if not (np.isfinite(h) and 0 < h <= t_end):
        raise DriveInputError(f"h = {h}: expected a time step in s with 0 < h <= t_end")
    if not (np.isfinite(output_step) and output_step >= h):
        raise DriveInputError(f"output_step = {output_step}: expected an output step in s >= h")
    import exudyn as exu

    wall0 = time.perf_counter()
    cb_kw = {} if cb_modes is None else {"cb_modes": cb_modes}
    drive = build_exudyn(model, mesh=mesh, mesh_law=mesh_law, creep=creep, q0=q0, sparse=sparse, stator=stator,
                         rings=rings, bodies=bodies, **cb_kw)
    add_sensors(drive)
    t_build = time.perf_counter() - wall0
    sim = simulation_settings(t_end, h, output_step, spectral_radius, sparse)
    tracker = None
    if track_events and mesh == "backlash":
        tracker = _EventTracker(drive, q0)
        drive.mbs.SetPostStepUserFunction(tracker)
    buf = io.StringIO()
    message, ok = "", True
    t_solve0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(buf), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ok = bool(exu.SolveDynamic(drive.mbs, sim, solverType=exu.DynamicSolverType.GeneralizedAlpha,
                                       storeSolver=True))
    except Exception as e:  # Exudyn raises on a failed Newton iteration
        ok, message = False, f"Exudyn solver failed: {e}"
    t_solve = time.perf_counter() - t_solve0
    t, q, qd = collect(drive)
    if not ok and not message:
        message = "Exudyn solver did not finish: " + " ".join(buf.getvalue().split())[-300:]
    finite = np.all(np.isfinite(q), axis=0) & np.all(np.isfinite(qd), axis=0)
    if not finite.all():
        k = int(np.argmin(finite))
        t, q, qd = t[:k], q[:, :k], qd[:, :k]
        ok, message = False, message or f"state not finite at t = {t[-1] if k else 0.0:.6g} s"
    if ok and t.size and t[-1] < t_end - 0.5 * output_step:
        ok, message = False, f"Exudyn stopped at t = {t[-1]:.6g} s before t_end = {t_end} s"
    info = {"h": h, "output_step": output_step, "mesh_law": mesh_law if mesh == "backlash" else "linear matrix",
            "creep": creep, "stator": stator, "rings": rings, "spectral_radius": spectral_radius, "linear_solver": "EigenSparse" if sparse else "EXUdense",
            "modified_newton": True, "build_s": t_build, "solve_s": t_solve, "n_ode2": drive.n_ode2,
            "inventory": drive.inventory, "bodies": bodies, **solver_statistics(drive.mbs)}
    if drive.cb_info:
        info["craig_bampton"] = drive.cb_info
    events = None  # without tracking, RunResult counts events from the output samples
    if tracker is not None:
        events = tuple(tracker.events)
        info["first_mesh_opening_step_s"] = next((e.time for e in events if e.before == CONTACT), None)
    return RunResult(model=model, engine="exudyn", mesh=mesh, solver=SOLVER_NAME, t=t, q=q, qd=qd, events=events,
                     events_located="at the solver steps (delta interpolated linearly)",
                     wall_time_s=time.perf_counter() - wall0, complete=ok, message=message, info=info)
