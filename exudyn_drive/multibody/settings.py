"""Exudyn's SimulationSettings for a run of the drive, and the user's changes to them.

The run fixes what makes it this run: the end time and number of steps (``t_end``, ``h``) and the
sensor period (``output_step``). Everything else has the defaults below and can be changed by the
caller: an Exudyn `SimulationSettings` object as the base, and/or a dict of its fields, dotted
(``{"timeIntegration.newton.relativeTolerance": 1e-8}``) or nested (``{"timeIntegration":
{"newton": {"relativeTolerance": 1e-8}}}``), applied last, so it may override anything.
"""
from __future__ import annotations

import difflib
from typing import Any

from ..errors import DriveInputError, finite_number

# fixed by the run itself (t_end, h, output_step), not by a change of the settings
RUN_FIELDS = {"timeIntegration.endTime": "t_end", "timeIntegration.numberOfSteps": "t_end / h",
              "timeIntegration.startTime": "the fault at t = 0", "solution.sensors.writePeriod": "output_step"}


def default_settings(t_end: float, h: float, output_step: float, spectral_radius: float = 1.0,
                     sparse: bool = True, verbose: bool = False, base=None):
    """The drive's settings: generalized-alpha with a fixed step h, modified Newton, sparse LU."""
    import exudyn as exu

    sim = exu.SimulationSettings() if base is None else base
    ti = sim.timeIntegration
    ti.endTime = float(t_end)
    ti.numberOfSteps = int(round(t_end / h))
    sim.solution.sensors.writePeriod = float(output_step)
    if base is not None:  # the caller's own settings: only the run's definition above is imposed
        return sim
    ti.verboseMode = 1 if verbose else 0
    ti.stepInformation = 3 if verbose else 0  # progress every 2 s and the step information
    ti.adaptiveStep = False  # a fixed step, as the comparison with the reference needs
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = 1e-10
    ti.newton.absoluteTolerance = 1e-10
    ti.generalizedAlpha.spectralRadius = float(spectral_radius)
    ti.generalizedAlpha.computeInitialAccelerations = True
    sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse if sparse else exu.LinearSolverType.EXUdense
    sim.solution.file.write = False
    sim.show.statistics = verbose
    sim.show.computationTime = verbose
    sim.show.globalTimers = False
    sim.parallel.numberOfThreads = 1
    return sim


def _flatten(changes: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in changes.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def apply_changes(sim, changes: dict) -> None:
    """Set the dotted or nested fields of ``changes`` on ``sim``; an unknown field or a value of the
    wrong type is a one-line DriveInputError naming the field."""
    if not isinstance(changes, dict):
        raise DriveInputError(f"simulation_settings = {changes!r}: expected an exudyn.SimulationSettings or a dict "
                              "of its fields")
    for path, value in _flatten(changes).items():
        if path in RUN_FIELDS:
            raise DriveInputError(f"simulation setting {path!r}: set by the run ({RUN_FIELDS[path]}), not here")
        tree, walked = sim.GetDictionary(), []
        parts = path.split(".")
        for part in parts:
            if not isinstance(tree, dict) or part not in tree:
                known = list(tree) if isinstance(tree, dict) else []
                near = difflib.get_close_matches(part, known, n=1)
                hint = f"; did you mean {'.'.join(walked + [near[0]])!r}?" if near else ""
                where = ".".join(walked) or "SimulationSettings"
                raise DriveInputError(f"simulation setting {path!r}: {where} has no field {part!r}{hint}")
            tree = tree[part]
            walked.append(part)
        if isinstance(tree, dict):
            raise DriveInputError(f"simulation setting {path!r}: is a group of settings, expected one of its "
                                  f"fields {sorted(tree)}")
        try:
            setattr(_owner(sim, path), parts[-1], value)
        except Exception as e:  # Exudyn's own type check (ExudynTypeError) names the expected type
            raise DriveInputError(f"simulation setting {path!r} = {value!r}: {str(e).splitlines()[0]}") from None



def _owner(sim, path: str):
    """The settings group that holds the dotted field ``path`` ('timeIntegration.endTime' -> sim.timeIntegration)."""
    obj = sim
    for part in path.split(".")[:-1]:
        obj = getattr(obj, part)
    return obj


def get_setting(sim, path: str):
    """The value of the dotted field ``path`` of SimulationSettings ``sim``."""
    return getattr(_owner(sim, path), path.rsplit(".", 1)[-1])

def solver_settings(t_end: float, h: float, output_step: float, spectral_radius: float = 1.0, sparse: bool = True,
                    verbose: bool = False, simulation_settings=None):
    """The settings of one run: the drive's defaults, or the caller's SimulationSettings, then a dict of changes."""
    import exudyn as exu

    if not (finite_number(spectral_radius) and 0.0 <= spectral_radius <= 1.0):
        raise DriveInputError(f"spectral_radius = {spectral_radius!r}: expected the generalized-alpha spectral "
                              "radius, a number from 0 to 1")
    base, changes = None, None
    if isinstance(simulation_settings, exu.SimulationSettings):
        base = simulation_settings
    elif simulation_settings is not None:
        changes = simulation_settings
    sim = default_settings(t_end, h, output_step, spectral_radius, sparse, verbose, base)
    if changes is not None:
        apply_changes(sim, changes)
    return sim
