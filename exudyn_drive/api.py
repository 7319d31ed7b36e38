"""The public entry points, one import away: parameters, model, simulation on either engine.

One vocabulary for every engine and command: ``t_end`` the simulated time after the fault [s],
``output_step`` the interval of the stored samples [s], ``h`` the time step of a fixed-step
integrator [s] (Exudyn's generalized-alpha, the matrix engine's Newmark), ``modes`` the master
modes of the condensed model (matrix engine; None = all 187 coordinates).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .drive import dofs
from .drive.model import DriveModel
from .errors import DriveInputError, finite_number
from .parameters import DriveParameters, data_file, load_parameters
from .results import RunResult

ENGINES = ("exudyn", "matrix")
# options each engine takes besides model, mesh, t_end, output_step (see run_matrix / run_exudyn)
ENGINE_OPTIONS = {
    "matrix": ("solver", "modes", "h", "event_step"),
    "exudyn": ("h", "mesh_law", "creep", "stator", "rings", "bodies", "cb_modes", "spectral_radius",
               "track_events", "sparse", "q0", "before_solve", "simulation_settings", "verbose",
               "exudyn_sensor_dir", "solution_file", "graphics"),
}


def check_engine_options(engine: str, options: dict) -> None:
    """Refuse an option the chosen engine does not have (it would be silently ignored otherwise)."""
    if engine not in ENGINES:
        raise DriveInputError(f"engine = {engine!r}: expected one of {ENGINES}")
    for key in options:
        if key in ENGINE_OPTIONS[engine]:
            continue
        other = [e for e in ENGINES if e != engine and key in ENGINE_OPTIONS[e]]
        where = f"only the {other[0]} engine has it" if other else "no engine has it"
        raise DriveInputError(f"option {key!r} for engine {engine!r}: {where}; expected one of "
                              f"{ENGINE_OPTIONS[engine]}")


def check_run_arguments(engine: str, t_end, output_step, options: dict) -> None:
    """Refuse, naming the argument, before anything is built: a time that is not a positive number, an
    output_step longer than t_end, a number of master modes that is not an integer from 1 to 187, a time step
    h the run would not use (the exact solver), could not (longer than output_step), or that does not divide
    output_step into whole steps (`check_whole_steps`; the Exudyn engine's default 1e-5 s included)."""
    times = {"t_end": t_end, "output_step": output_step, **({"h": options["h"]} if options.get("h") is not None
                                                              else {})}
    for name, x in times.items():
        if not finite_number(x) or x <= 0:
            raise DriveInputError(f"{name} = {x!r}: expected a positive time in s")
    if output_step > t_end * (1 + 1e-12):
        raise DriveInputError(f"output_step = {output_step:g} s: expected at most t_end = {t_end:g} s (a run of less "
                              "than one output interval computes nothing)")
    modes = options.get("modes")
    if modes is not None and (isinstance(modes, bool) or not isinstance(modes, (int, np.integer))
                              or not 1 <= modes <= dofs.N_DOF):
        raise DriveInputError(f"modes = {modes!r}: expected an integer number of master modes from 1 to "
                              f"{dofs.N_DOF}, or None (the full model)")
    event_step = options.get("event_step")
    if event_step is not None:
        if options.get("solver", "exact") != "exact":
            raise DriveInputError(f"event_step = {event_step!r}: only the exact solver has an event grid; expected "
                                  "no event_step (or solver='exact')")
        if not finite_number(event_step) or event_step < output_step * (1 - 1e-12):
            raise DriveInputError(f"event_step = {event_step!r}: expected a time in s of at least output_step = "
                                  f"{output_step:g} s (the event grid is 2^e output steps), or None")
    h = options.get("h")
    if engine == "matrix" and h is not None and options.get("solver", "exact") == "exact":
        raise DriveInputError(f"h = {h!r}: the exact propagator has no integration step; expected no h "
                              "(or solver='implicit')")
    if h is not None and h > output_step:
        raise DriveInputError(f"h = {h:g} s: expected a time step at most output_step = {output_step:g} s")
    fixed_step = engine == "exudyn" or options.get("solver", "exact") == "implicit"
    if fixed_step:
        check_whole_steps(1e-5 if h is None else h, output_step, "h" if h is not None else "h (default)")


def check_whole_steps(h: float, output_step: float, name: str = "h") -> None:
    """A fixed-step integrator samples every output_step / h steps: refuse a step that does not divide the
    output interval (the samples would drift off the output grid, by up to a step)."""
    ratio = output_step / h
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise DriveInputError(f"{name} = {h:g} s: expected a step that divides output_step = {output_step:g} s into "
                              f"whole steps (output_step / h = {ratio:.6g})")


def simulate(model: DriveModel, engine: str = "exudyn", mesh: str = "backlash", t_end: float = 0.2,
             output_step: float = 1e-4, **options) -> RunResult:
    """Simulate the short circuit of ``model`` on one engine; the same `RunResult` either way.

    matrix options: solver ("exact" | "implicit"), modes (condensed model, eq. 36-38), h (implicit step),
    event_step (a finer event grid for the exact solver: its longest step; the default, min(1e-4 s,
    1.7 / omega_mesh), is also the coarsest, `reference.exact`).
    exudyn options: h (time step, default 1e-5 s), mesh_law ("symbolic" | "python"), creep
    ("linear" | "nonlinear"), stator and rings ("linear" | "rigid"), bodies ("full" |
    "craig_bampton") and cb_modes, spectral_radius, track_events, sparse, q0 (`multibody.solve.run_exudyn`).
    """
    check_engine_options(engine, options)
    check_run_arguments(engine, t_end, output_step, options)
    if engine == "matrix":
        from .reference.run import run_matrix

        return run_matrix(model, mesh=mesh, t_end=t_end, output_step=output_step, **options)
    from .multibody.solve import run_exudyn

    return run_exudyn(model, mesh=mesh, t_end=t_end, output_step=output_step, **options)


def simulate_signals(model: DriveModel, engine: str = "exudyn", mesh: str = "backlash", t_end: float = 0.2,
                     output_step: float = 1e-4, **options):
    """`simulate` for a caller that needs the run's signals only (`signal`, `event_summary`, the outcome).

    The same run with the same options; on the matrix engine its `reference.run.SystemRun` (the
    signals evaluated on the system's coordinates, q not formed: a condensed run's row of a
    load map costs less), on Exudyn the `RunResult`.
    """
    check_engine_options(engine, options)
    check_run_arguments(engine, t_end, output_step, options)
    if engine == "matrix":
        from .reference.run import solve_matrix

        return solve_matrix(model, mesh=mesh, t_end=t_end, output_step=output_step, **options)
    return simulate(model, engine, mesh, t_end, output_step, **options)


def paper_case(params=None, **changes) -> DriveModel:
    """The drive at the operating point of its data (the default data: the paper's s0 = 0.005, 200 km/h,
    N0 = 1e5 N); ``params``: a `DriveParameters`, a parameter file's path, or None (the default data);
    ``changes`` are passed to `DriveModel.build` (s0, speed [m/s], phase)."""
    unknown = sorted(set(changes) - {"s0", "speed", "phase"})
    if unknown:
        raise DriveInputError(f"paper_case: unknown argument {unknown[0]!r}; expected s0, speed [m/s] or phase [rad]")
    for key in ("s0", "speed"):
        x = changes.get(key)
        if x is not None and (isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer))):
            raise DriveInputError(f"{key} = {x!r}: expected a number" + (" in m/s" if key == "speed" else ""))
    if params is None or isinstance(params, (str, Path)):
        params = load_parameters(params)
    elif not isinstance(params, DriveParameters):
        raise DriveInputError(f"params = {type(params).__name__}: expected DriveParameters (load_parameters), "
                              "a parameter file's path or None")
    return DriveModel.build(params, **changes)


__all__ = ["DriveModel", "RunResult", "data_file", "load_parameters", "paper_case", "simulate",
           "simulate_signals"]
