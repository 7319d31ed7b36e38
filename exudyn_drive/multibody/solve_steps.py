"""The steps of an Exudyn run that every drive build shares: input checks, the solve with its failure
handling, the solver's statistics, the solution file (`solve.run_exudyn`, `ffrf.run.run_ffrf`)."""
from __future__ import annotations

import contextlib
import io
import signal
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import INTERRUPTED, DriveInputError
from .divergence import energy_growth_stop

if TYPE_CHECKING:
    from .assembled import ExudynDrive


def keep_what_holds(model, t: np.ndarray, q: np.ndarray, qd: np.ndarray, ok: bool, message: str, backlash: bool,
                    law, t_end: float, output_step: float) -> tuple:
    """(t, q, qd, ok, message) cut at the first non-finite state or where the energy grew beyond the work
    of the forces (`divergence.energy_growth_stop`, as every engine), and a run that ended early marked so."""
    finite = np.all(np.isfinite(q), axis=0) & np.all(np.isfinite(qd), axis=0)
    if not finite.all():
        k = int(np.argmin(finite))
        t, q, qd = t[:k], q[:, :k], qd[:, :k]
        ok, message = False, message or f"state not finite at t = {t[-1] if k else 0.0:.6g} s"
    stop = energy_growth_stop(model, t, q, qd, backlash, law)
    if stop is not None:  # keep the samples up to that one
        t, q, qd = t[:stop[0] + 1], q[:, :stop[0] + 1], qd[:, :stop[0] + 1]
        ok, message = False, message or stop[1]
    if ok and t.size and t[-1] < t_end - 0.5 * output_step:
        ok, message = False, f"Exudyn stopped at t = {t[-1]:.6g} s before t_end = {t_end} s"
    return t, q, qd, ok, message


def solver_statistics(mbs) -> dict:
    """What the dynamic solver reports after a run (steps, Newton iterations, Jacobians, timers)."""
    solver = mbs.sys.get("dynamicSolver")
    if solver is None:
        return {}
    out = {key: int(getattr(solver.it, key)) for key in
           ("currentStepIndex", "newtonStepsCount", "newtonJacobiCount", "rejectedModifiedNewtonSteps",
            "discontinuousIterationsCount") if hasattr(solver.it, key)}
    timer = solver.timer
    out["solver_total_s"] = float(timer.total)
    for key in ("factorization", "newtonIncrement", "ODE2RHS", "jacobianODE2", "massMatrix", "python",
                "writeSolution", "postNewton", "errorEstimator", "integrationFormula", "overhead"):
        if hasattr(timer, key):
            out[f"timer_{key}_s"] = float(getattr(timer, key))
    return out


def write_solution_file(sim, path: str | Path, period: float) -> None:
    """Exudyn's solution file for its SolutionViewer: binary, coordinates (no velocities), every ``period``."""
    f = sim.solution.file
    f.write, f.name, f.writePeriod, f.binary = True, str(path), float(period), True
    f.export.velocities = f.export.accelerations = False


def assemble_for_solve(drive: ExudynDrive, before_solve, solution_file: str | Path | None,
                       output_step: float) -> None:
    """Switch on the solution file if asked, assemble, run the user's ``before_solve(drive)`` (its error a
    one-line DriveInputError) and assemble again for what it added."""
    if solution_file is not None:
        write_solution_file(drive.simulation_settings, solution_file, output_step)
    drive.mbs.Assemble()
    if before_solve is not None:
        import exudyn as exu

        from .settings import RUN_FIELDS, get_setting

        fixed = {f: get_setting(drive.simulation_settings, f) for f in RUN_FIELDS}
        try:
            before_solve(drive)
        except Exception as e:
            raise DriveInputError(f"before_solve raised {type(e).__name__}: {e}") from e
        sim = drive.simulation_settings
        if not isinstance(sim, exu.SimulationSettings):
            raise DriveInputError(f"before_solve set drive.simulation_settings to {type(sim).__name__}: expected "
                                  "exudyn.SimulationSettings (change its fields instead)")
        for f, value in fixed.items():
            if get_setting(sim, f) != value:
                raise DriveInputError(f"before_solve changed the simulation setting {f!r} from {value!r} to "
                                      f"{get_setting(sim, f)!r}: it is set by the run ({RUN_FIELDS[f]}), not here")
        try:
            drive.mbs.Assemble()
        except Exception as e:  # an item before_solve added that does not fit (Exudyn's ModelError)
            why = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise DriveInputError(f"before_solve: the system does not assemble with what it added: {why}") from e


def _check_run(t_end: float, h: float, output_step: float) -> None:
    if not (np.isfinite(t_end) and t_end > 0):
        raise DriveInputError(f"t_end = {t_end}: expected a positive duration in s")
    if not (np.isfinite(h) and 0 < h <= t_end):
        raise DriveInputError(f"h = {h}: expected a time step in s with 0 < h <= t_end")
    if not (np.isfinite(output_step) and output_step >= h):
        raise DriveInputError(f"output_step = {output_step}: expected an output step in s >= h")


@contextlib.contextmanager
def stop_on_first_interrupt(mbs):
    """While the solver runs, a first Ctrl-C (SIGINT) sets Exudyn's stop flag (what the renderer's quit
    key does): the solve ends after the current step, without an exception inside a user function,
    and the run keeps what it computed. A second Ctrl-C raises KeyboardInterrupt as usual. Yields a dict
    whose ``"interrupted"`` becomes True; on the way out the handler and the flag (it stays with the
    system: a later solve must run) are put back. Only in the main thread with Python's default SIGINT
    handler (elsewhere Ctrl-C behaves as before)."""
    state = {"interrupted": False}
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield state
        return

    def first_interrupt(signum, frame):
        state["interrupted"] = True
        signal.signal(signal.SIGINT, signal.default_int_handler)
        mbs.SetRenderEngineStopFlag(True)

    signal.signal(signal.SIGINT, first_interrupt)
    try:
        yield state
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if state["interrupted"]:
            mbs.SetRenderEngineStopFlag(False)


def _solve(drive: ExudynDrive, sim, verbose: bool) -> tuple[bool, str]:
    """SolveDynamic; a solver failure or a Ctrl-C ends the run (incomplete, with the reason), anything
    else (a bug in a user function: Exudyn's ModelError) is raised."""
    import exudyn as exu

    buf = io.StringIO()
    quiet = contextlib.nullcontext() if verbose else contextlib.redirect_stdout(buf)
    with stop_on_first_interrupt(drive.mbs) as interrupt:
        try:
            with quiet:
                ok = bool(drive.mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha,
                                                 storeSolver=True))
        except exu.ExudynValueError as e:  # a setting out of Exudyn's range (checked when the solve starts)
            why = str(e).splitlines()[0].split(" [Python file")[0]  # without where in our code Exudyn was called
            raise DriveInputError(f"simulation settings: Exudyn refused them: {why}") from None
        except exu.SolverError as e:  # Newton failed, the step could not be completed
            return False, f"Exudyn solver failed: {e}; " + " ".join(buf.getvalue().split())[-300:]
        except exu.ModelError as e:  # raised in a Python user function: a bug, unless Ctrl-C arrived there
            if not (interrupt["interrupted"] or "KeyboardInterrupt" in str(e)):
                raise
            return False, f"{INTERRUPTED} during a Python user function of the solve)"
    if interrupt["interrupted"]:
        return False, f"{INTERRUPTED}): the solve ended after the step it was in"
    return ok, "" if ok else "Exudyn solver did not finish: " + " ".join(buf.getvalue().split())[-300:]
