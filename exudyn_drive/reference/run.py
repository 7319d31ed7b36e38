"""The matrix reference engine end to end: model -> system -> solver -> `RunResult`."""
from __future__ import annotations

import time

import numpy as np

from ..analysis.condensation import master_modes
from ..drive.model import DriveModel
from ..errors import DriveInputError
from ..results import RunResult
from .exact import propagate_exact
from .system import PiecewiseLinearSystem

SOLVERS = ("exact", "implicit")


def build_system(model: DriveModel, mesh: str = "backlash", modes: int | None = None) -> PiecewiseLinearSystem:
    """The full system of eq. (27), or the condensed one of eq. (38) with m = modes."""
    system = PiecewiseLinearSystem.from_model(model, mesh)
    if modes is not None and modes < system.n:
        system = system.condensed(master_modes(model, modes))
    return system


def run_matrix(model: DriveModel, mesh: str = "backlash", solver: str = "exact", modes: int | None = None,
               t_end: float = 0.2, output_step: float = 1e-4, h: float = 1e-5) -> RunResult:
    """Simulate the fault with the matrix engine; output every ``output_step`` [s].

    solver: "exact" (event-driven exact propagator; ``h`` is not used) or "implicit" (Newmark with the
    time step ``h`` [s], output every round(output_step / h) steps); modes: master modes of the
    condensed model (eq. 36-38), None for the full 187 DOF.
    """
    if solver not in SOLVERS:
        raise DriveInputError(f"solver = {solver!r}: expected one of {SOLVERS}")
    if not (np.isfinite(t_end) and t_end > 0):
        raise DriveInputError(f"t_end = {t_end}: expected a positive duration in s")
    t0 = time.perf_counter()
    system = build_system(model, mesh, modes)
    if solver == "exact":
        traj = propagate_exact(system, t_end, output_step)
    else:
        from .implicit import integrate_implicit

        every = max(1, int(round(output_step / h)))
        traj = integrate_implicit(system, t_end, h, output_every=every)
    q, qd = system.full(traj.y), system.full(traj.yd)
    return RunResult(model=model, engine="matrix", mesh=mesh, solver=traj.solver, t=traj.t, q=q, qd=qd,
                     events=traj.events, modes=modes if system.basis is not None else None,
                     events_located="exactly (root of delta inside the step)" if solver == "exact"
                     else "at the solver steps (delta interpolated linearly)",
                     wall_time_s=time.perf_counter() - t0, complete=traj.complete, message=traj.message,
                     info=dict(traj.info))
