"""The matrix reference engine end to end: model -> system -> solver -> `RunResult`.

A run that cannot go on stops and says why (``complete`` False, ``message``), keeping what it
computed: a non-finite state or a mesh deformation beyond any plausible motion (the exact
propagator), a failed Newton iteration (the implicit solver), energy growth beyond the work of
the forces (`analysis.divergence`: checked during the implicit solve, after the exact one), and
a numerical failure of the linear algebra on degenerate data (numpy's LinAlgError; a ValueError
or FloatingPointError where the system's matrices are not finite, the mass matrix is singular to
working precision or the eigenfrequencies are beyond what double precision integrates). Any
other exception is a bug and propagates.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sl

from ..analysis.condensation import master_modes
from ..analysis.divergence import first_energy_growth, growth_message
from ..analysis.signals import ModalCoordinates, Signal, derived_signals
from ..drive.model import DriveModel
from ..errors import DriveInputError
from ..results import RunResult, SignalAccess, outcome
from .exact import propagate_exact
from .system import PiecewiseLinearSystem
from .trajectory import Trajectory

SOLVERS = ("exact", "implicit")
MAX_FREQUENCY_HZ = 1e9  # beyond this the data are degenerate for a run of milliseconds to seconds
MAX_MASS_CONDITION = 1e14


def build_system(model: DriveModel, mesh: str = "backlash", modes: int | None = None) -> PiecewiseLinearSystem:
    """The full system of eq. (27), or the condensed one of eq. (38) with m = modes."""
    system = PiecewiseLinearSystem.from_model(model, mesh)
    if modes is not None and modes < system.n:
        system = system.condensed(master_modes(model, modes))
    return system


def degenerate_data(system: PiecewiseLinearSystem) -> str | None:
    """Why the system's data cannot be integrated in double precision, or None if they look sound."""
    for name in ("M", "B", "K", "f_const", "load_shape", "y0"):
        if not np.all(np.isfinite(getattr(system, name))):
            return f"the system's {name} is not finite"
    try:
        m = np.linalg.eigvalsh(system.M)
        if m.min() <= 0 or m.max() / m.min() > MAX_MASS_CONDITION:
            return (f"the mass matrix is singular to working precision (eigenvalues {m.min():.3g} to {m.max():.3g}); "
                    "check the masses and inertias")
        w2 = sl.eigh(system.K, system.M, eigvals_only=True)
    except (np.linalg.LinAlgError, ValueError) as e:
        return f"the eigenvalue problem of K and M fails ({e})"
    f_max = float(np.sqrt(max(w2.max(), 0.0)) / (2 * np.pi))
    mesh_hz = float(np.sqrt(abs(system.k_G) * float(system.c @ np.linalg.solve(system.M, system.c))) / (2 * np.pi))
    if not (np.isfinite(f_max) and np.isfinite(mesh_hz)) or max(f_max, mesh_hz) > MAX_FREQUENCY_HZ:
        return (f"the largest eigenfrequency is {max(f_max, mesh_hz):.3g} Hz (mesh stiffness and masses), beyond "
                f"{MAX_FREQUENCY_HZ:g} Hz; check the stiffnesses and masses")
    return None


def screen_data(system: PiecewiseLinearSystem) -> str | None:
    """`degenerate_data`'s verdict from O(n^2) checks only (finite matrices, the mass matrix's diagonal,
    the mesh frequency from it), run before every solve; None if nothing is visibly wrong."""
    for name in ("M", "B", "K", "f_const", "load_shape", "y0"):
        if not np.all(np.isfinite(getattr(system, name))):
            return f"the system's {name} is not finite"
    d = np.diag(system.M)
    if d.min() <= 0 or d.max() / d.min() > MAX_MASS_CONDITION:
        return (f"the mass matrix is singular to working precision (diagonal {d.min():.3g} to {d.max():.3g}); "
                "check the masses and inertias")
    mesh_hz = float(np.sqrt(abs(system.k_G) * float(np.sum(system.c ** 2 / d))) / (2 * np.pi))
    if not np.isfinite(mesh_hz) or mesh_hz > MAX_FREQUENCY_HZ:
        return (f"the mesh frequency is about {mesh_hz:.3g} Hz (k_G and the masses at the mesh), beyond "
                f"{MAX_FREQUENCY_HZ:g} Hz; check the mesh stiffness and the masses")
    return None


def _stopped(model: DriveModel, mesh: str, solver: str, modes, message: str, wall0: float) -> RunResult:
    """A run that computed nothing beyond its start state (t = 0), with the reason."""
    q0 = model.static_state[:, None]
    return RunResult(model=model, engine="matrix", mesh=mesh, solver=solver, t=np.zeros(1), q=q0.copy(),
                     qd=np.zeros_like(q0), events=(), modes=modes, wall_time_s=time.perf_counter() - wall0,
                     complete=False, message=message, info={})


def _truncate(traj: Trajectory, k: int, message: str) -> Trajectory:
    """The trajectory up to and including sample k, stopped with ``message``."""
    t_k = traj.t[k]
    return Trajectory(t=traj.t[:k + 1], y=traj.y[:, :k + 1], yd=traj.yd[:, :k + 1],
                      events=tuple(e for e in traj.events if e.time <= t_k), solver=traj.solver,
                      info={**traj.info, "stopped_at_sample": k}, complete=False, message=message)


def energy_check(system: PiecewiseLinearSystem, traj: Trajectory) -> Trajectory:
    """`traj`, or its part up to the first sample whose energy grew beyond the work of the forces.

    The exact propagator's output finer than its event grid is checked on the event grid's points (every
    ``info["event_grid_stride"]``-th sample, and the last): the same resolution as a run at that output step,
    without the products M q', K q, B q' at every sample (most of a 100 kHz run's time otherwise)."""
    stride = int(traj.info.get("event_grid_stride", 1))
    nt = traj.t.size
    at = slice(None) if stride == 1 else np.unique(np.r_[np.arange(0, nt, stride), nt - 1])
    t = traj.t[at]
    E, P_in, P_d = system.energy_terms(t, traj.y[:, at], traj.yd[:, at])
    k = first_energy_growth(t, E, P_in, P_d)
    if k is None:
        return traj
    sample = k if stride == 1 else int(at[k])
    return _truncate(traj, sample, growth_message(float(traj.t[sample]), float(E[k]), float(E[0])))


@dataclass(frozen=True, eq=False)
class SystemRun(SignalAccess):
    """A matrix-engine run kept in its system's coordinates (modal for a condensed model): q not formed.

    The same run as its `RunResult` (`result()`), with the same signals evaluated on
    `ModalCoordinates`: equal up to rounding, without forming the n x nt arrays q and q'. For an
    evaluator that needs signals only (the load map's row); files, summary and the energy balance
    come from `result()`.
    """

    model: DriveModel
    system: PiecewiseLinearSystem
    traj: Trajectory
    mesh: str
    solver_kind: str  # "exact" or "implicit"
    requested_modes: int | None
    wall0: float  # time.perf_counter() at the run's start

    engine = "matrix"

    @property
    def t(self) -> np.ndarray:
        return self.traj.t

    @property
    def events(self) -> tuple:
        return self.traj.events

    @property
    def solver(self) -> str:
        return self.traj.solver

    @property
    def modes(self) -> int | None:
        return self.requested_modes if self.system.basis is not None else None

    @property
    def events_located(self) -> str:
        return ("exactly (root of delta inside the step)" if self.solver_kind == "exact"
                else "at the solver steps (delta interpolated linearly)")

    @property
    def complete(self) -> bool:
        return outcome(self.t, self.traj.complete, self.traj.message)[0]

    @property
    def message(self) -> str:
        return outcome(self.t, self.traj.complete, self.traj.message)[1]

    @cached_property
    def coordinates(self) -> tuple:
        """q and q': `ModalCoordinates` of a condensed run (their rows formed as the signals read them)."""
        V, y, yd = self.system.basis, self.traj.y, self.traj.yd
        return (y, yd) if V is None else (ModalCoordinates(V, y), ModalCoordinates(V, yd))

    @cached_property
    def signals(self) -> list[Signal]:
        return derived_signals(self.model, self.t, *self.coordinates, backlash=self.mesh == "backlash")

    def signal(self, name: str) -> Signal:
        """The signal ``name``, computed alone (only the rows of q it reads) unless all signals are there."""
        if "signals" not in self.__dict__:
            found = derived_signals(self.model, self.t, *self.coordinates, backlash=self.mesh == "backlash",
                                    names=(name,))
            if found:
                return found[0]
        return super().signal(name)

    def result(self) -> RunResult:
        """The run as a `RunResult`: q and q' formed from the system's coordinates."""
        traj, system = self.traj, self.system
        q, qd = system.full(traj.y), system.full(traj.yd)
        return RunResult(model=self.model, engine="matrix", mesh=self.mesh, solver=traj.solver, t=traj.t, q=q, qd=qd,
                         events=traj.events, modes=self.modes, events_located=self.events_located,
                         wall_time_s=time.perf_counter() - self.wall0, complete=traj.complete,
                         message=traj.message, info=dict(traj.info))


def run_matrix(model: DriveModel, mesh: str = "backlash", solver: str = "exact", modes: int | None = None,
               t_end: float = 0.2, output_step: float = 1e-4, h: float = 1e-5,
               event_step: float | None = None) -> RunResult:
    """Simulate the fault with the matrix engine; output every ``output_step`` [s].

    solver: "exact" (event-driven exact propagator; ``h`` is not used) or "implicit" (Newmark with the
    time step ``h`` [s], output every round(output_step / h) steps); modes: master modes of the
    condensed model (eq. 36-38), None for the full 187 DOF; event_step: a finer event grid for the exact
    solver, its longest step [s] (`reference.exact.ExactPropagator`; None: the finer of 1e-4 s and 1.7 / omega_mesh,
    or the output step when that is longer, which is also the coarsest grid; the output step itself: regime
    changes looked for at every output interval).
    """
    run = solve_matrix(model, mesh, solver, modes, t_end, output_step, h, event_step)
    return run.result() if isinstance(run, SystemRun) else run


def solve_matrix(model: DriveModel, mesh: str = "backlash", solver: str = "exact", modes: int | None = None,
                 t_end: float = 0.2, output_step: float = 1e-4, h: float = 1e-5,
                 event_step: float | None = None) -> "SystemRun | RunResult":
    """`run_matrix` up to the coordinates q: its `SystemRun`, or the `RunResult` of a run that did not start
    or failed numerically (nothing beyond the start state)."""
    if solver not in SOLVERS:
        raise DriveInputError(f"solver = {solver!r}: expected one of {SOLVERS}")
    if not (np.isfinite(t_end) and t_end > 0):
        raise DriveInputError(f"t_end = {t_end}: expected a positive duration in s")
    t0 = time.perf_counter()
    name = "exact" if solver == "exact" else "implicit-newmark"
    try:
        system = build_system(model, mesh, modes)
        why = screen_data(system)
        if why is not None:
            return _stopped(model, mesh, name, modes, f"not started: {why}", t0)
        if solver == "exact":
            traj = energy_check(system, propagate_exact(system, t_end, output_step, event_step=event_step))
        else:
            from .implicit import integrate_implicit

            every = max(1, int(round(output_step / h)))
            traj = integrate_implicit(system, t_end, h, output_every=every)
    except np.linalg.LinAlgError as e:
        return _stopped(model, mesh, name, modes, f"numerical failure of the {solver} solver: {e}", t0)
    except (ValueError, FloatingPointError, OverflowError, ZeroDivisionError) as e:
        why = degenerate_data(PiecewiseLinearSystem.from_model(model, mesh))
        if why is None:
            raise  # sound data: a bug
        return _stopped(model, mesh, name, modes, f"numerical failure of the {solver} solver "
                        f"({type(e).__name__}: {str(e).splitlines()[0][:100]}): {why}", t0)
    return SystemRun(model=model, system=system, traj=traj, mesh=mesh, solver_kind=solver, requested_modes=modes,
                     wall0=t0)
