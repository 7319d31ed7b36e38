"""Exudyn's solver settings of one FFRF solve (the run, the start's accelerations and the static relaxation share them)."""
from __future__ import annotations

from ..settings import apply_changes, default_settings
from .options import SPECTRAL_RADIUS

NEWTON = {"relativeTolerance": 1e-8, "absoluteTolerance": 1e-10}


def settings(duration: float, h: float, output_step: float, start: float = 0.0,
             spectral_radius: float = SPECTRAL_RADIUS, verbose: bool = False, changes=None):
    """Exudyn's settings of one FFRF solve from ``start`` over ``duration`` (dense LU, modified Newton)."""
    import exudyn as exu

    sim = default_settings(duration, h, output_step, spectral_radius, sparse=False, verbose=verbose)
    ti = sim.timeIntegration
    ti.startTime = float(start)
    ti.endTime = float(start + duration)
    ti.newton.relativeTolerance = NEWTON["relativeTolerance"]
    ti.newton.absoluteTolerance = NEWTON["absoluteTolerance"]
    sim.linearSolver.solverType = exu.LinearSolverType.EXUdense
    if isinstance(changes, dict):
        apply_changes(sim, changes)
    return sim
