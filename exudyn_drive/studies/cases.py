"""The cases of a sweep: operating points, what each computes, and their one description.

A sweep is a list of `Case` (speed [km/h], creepage s0, fault phase) and one `SweepConfig`
(``kind`` "load" = simulate the fault, "stability" = damped eigenvalues; the engine, mesh
model, solver, master modes, duration, output interval, integration step, parameter file).
`case_spec` turns both into a JSON-serialisable description that travels to the worker;
`case_id` names it (a readable prefix plus a hash of the whole description).
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Iterable

from ..errors import DriveInputError
from ..parameters.checks import s0_outside, speed_outside

KINDS = ("load", "stability")
ENGINES = ("matrix", "exudyn")
MESHES = ("backlash", "linear")
SOLVERS = ("exact", "implicit")
N_DOF = 187

# Master modes of the condensed model by default. Error (39) of the linear model is 8e-6 at
# m = 80, but the backlash model needs more: at the paper's point m = 80 finds none of the
# 18 back-flank contacts of the full model (10 of 15 contact losses, gear-force peak -7.6 %);
# m = 100 finds them (peaks within 0.6 %), m = 120 matches the full model's events.
DEFAULT_MODES = 120
# Integration step of the fixed-step integrators (Exudyn's generalized-alpha, the matrix
# engine's Newmark) when none is given: this, or the output interval if that is shorter.
DEFAULT_H = 1e-5


def integration_step(h: float | None, output_step: float) -> float:
    """The integration step [s] to use: ``h``, or `DEFAULT_H`, or the largest step below it that divides the
    output interval into whole steps (so that the samples lie on the output grid)."""
    if h is not None:
        return h
    n = output_step / DEFAULT_H
    if n <= 1.0:
        return output_step
    return DEFAULT_H if abs(n - round(n)) <= 1e-9 * n else output_step / math.ceil(n)


def uses_h(engine: str, solver: str | None) -> bool:
    """Whether the engine/solver integrates with a fixed step (the exact propagator does not)."""
    return engine == "exudyn" or solver == "implicit"


@dataclass(frozen=True)
class Case:
    """One operating point: speed [km/h], creepage s0 [-], fault phase (rad, "continuous", None = data)."""

    speed_kmh: float
    s0: float
    phase: float | str | None = None


def grid(speeds_kmh: Iterable[float], s0: Iterable[float],
         phases: Iterable[float | str | None] = (None,)) -> list[Case]:
    """All combinations, phase slowest, then speed, then s0."""
    return [Case(float(v), float(s), p) for p in phases for v in speeds_kmh for s in s0]


def check_case(case: Case) -> None:
    """Raise DriveInputError naming the option for an operating point that cannot be computed."""
    if not (math.isfinite(case.speed_kmh) and case.speed_kmh > 0):
        raise DriveInputError(f"option --speed-kmh: {case.speed_kmh} is not a positive speed in km/h")
    if not 0 < case.s0 < 0.5:
        raise DriveInputError(f"option --s0: {case.s0} is not a creepage between 0 and 0.5 (exclusive)")
    p = case.phase
    if not (p is None or p == "continuous" or (isinstance(p, (int, float)) and math.isfinite(p))):
        raise DriveInputError(f"option --phase: {p!r} is not a phase in rad or 'continuous'")



def check_in_characteristic(cases: Iterable[Case], overrides: dict | None, s0_option: str = "--s0") -> None:
    """Raise DriveInputError naming the option for an operating point outside the data's adhesion
    characteristic (every case would fail the same way; a rerun would not help)."""
    ad = parameters_of(overrides).adhesion
    for c in cases:
        if s0_outside(ad, c.s0):
            raise DriveInputError(f"option {s0_option} = {c.s0:g}: {s0_outside(ad, c.s0)}")
        if speed_outside(ad, c.speed_kmh / 3.6):  # in m/s, as `model_of` builds the case
            raise DriveInputError(f"option --speed-kmh = {c.speed_kmh:g}: {speed_outside(ad, c.speed_kmh / 3.6)}")

@dataclass(frozen=True)
class SweepConfig:
    """What every case computes. ``overrides``: a parsed parameter file (nested dict, as in TOML).

    ``output_step``: interval of the stored samples [s]; ``h``: integration step [s] of the
    fixed-step integrators (Exudyn, ``solver="implicit"``; None = `integration_step`'s default;
    the exact propagator has none); ``modes``: master modes of the condensed model (matrix
    engine; None = all 187 coordinates).
    """

    kind: str = "load"
    engine: str = "matrix"
    mesh: str = "backlash"
    solver: str = "exact"
    modes: int | None = DEFAULT_MODES
    t_end: float = 0.2
    output_step: float = 1e-4
    h: float | None = None
    overrides: dict | None = None
    params_name: str = "default"

    def check(self) -> None:
        """Raise DriveInputError naming the option for a bad value."""
        if self.kind not in KINDS:
            raise DriveInputError(f"kind = {self.kind!r}: expected one of {KINDS}")
        if self.kind == "stability":
            if self.modes is not None:
                raise DriveInputError(f"option --modes = {self.modes}: the stability map computes the eigenvalues "
                                      "of the full 187-DOF model; expected none")
            return
        check_simulation(self.engine, self.mesh, self.solver, self.modes, self.t_end, self.output_step, self.h)


def check_simulation(engine: str, mesh: str, solver: str, modes: int | None, t_end: float, output_step: float,
                     h: float | None) -> None:
    """The checks of one simulation's options, shared by ``run`` and the load sweeps (DriveInputError)."""
    if engine not in ENGINES:
        raise DriveInputError(f"option --engine = {engine!r}: expected one of {ENGINES}")
    if mesh not in MESHES:
        raise DriveInputError(f"option --mesh = {mesh!r}: expected one of {MESHES}")
    if solver not in SOLVERS:
        raise DriveInputError(f"option --solver = {solver!r}: expected one of {SOLVERS}")
    if modes is not None and not (isinstance(modes, int) and 1 <= modes <= N_DOF):
        raise DriveInputError(f"option --modes = {modes}: expected 1 <= M <= {N_DOF} or 'full'")
    if not (math.isfinite(t_end) and 0 < t_end < 1e3):
        raise DriveInputError(f"option --t-end = {t_end:g}: expected a positive duration in s (below 1000 s)")
    if not (math.isfinite(output_step) and 0 < output_step <= t_end):
        raise DriveInputError(f"option --rate: output interval {output_step:g} s, expected 0 < 1/rate <= "
                              f"t_end = {t_end:g} s")
    if engine == "exudyn" and modes is not None:
        raise DriveInputError(f"option --modes = {modes}: the condensed model runs on the matrix engine "
                              "(--engine matrix); the Exudyn engine runs the full 187-DOF model (--modes full)")
    if engine == "exudyn" and solver != "exact":
        raise DriveInputError(f"option --solver = {solver}: only the matrix engine has it (--engine matrix)")
    if h is not None:
        if not uses_h(engine, solver):
            raise DriveInputError(f"option --h = {h:g}: the exact propagator has no integration step; expected "
                                  "no --h (or --solver implicit, --engine exudyn)")
        if not (math.isfinite(h) and 0 < h <= output_step):
            raise DriveInputError(f"option --h = {h:g}: expected a time step in s, positive and at most the "
                                  f"output interval 1/rate = {output_step:g} s")
    if uses_h(engine, solver):
        from ..api import check_whole_steps

        check_whole_steps(integration_step(h, output_step), output_step,
                          "option --h" if h is not None else "option --h (default)")
    from .limits import check_run_resources

    check_run_resources(engine, t_end, output_step, integration_step(h, output_step) if uses_h(engine, solver) else None,
                        h_given=h is not None)


def case_spec(case: Case, config: SweepConfig) -> dict:
    """The full, JSON-serialisable description of one case; it travels to the worker.

    Besides the options: ``data``, a digest of the merged parameter set (default data and
    overrides, `provenance.data_digest`), and ``code``, the version of the code that computes it
    (`provenance.code_version`); a stored case of other data or other code is not reused.
    """
    from .provenance import code_version, data_digest

    engine = config.engine if config.kind == "load" else None
    spec = {"kind": config.kind, "speed_kmh": case.speed_kmh, "s0": case.s0,
            "overrides": config.overrides or {}, "params_name": config.params_name,
            "data": data_digest(parameters_of(config.overrides)), "code": code_version(engine)}
    if config.kind == "load":
        matrix = config.engine == "matrix"
        h = integration_step(config.h, config.output_step) if uses_h(config.engine, config.solver) else None
        spec.update(phase=case.phase, engine=config.engine, mesh=config.mesh,
                    solver=config.solver if matrix else None, modes=config.modes if matrix else None,
                    t_end=config.t_end, output_step=config.output_step, h=h)
    else:  # eigenvalues of the full model: no phase, no engine
        spec.update(modes=None)
    return spec


def case_id(spec: dict) -> str:
    """Readable and unique: ``load_v200_s0.005_pcontinuous_1a2b3c4d5e6f``.

    The hash covers the whole description but the code version: a case computed by older code
    keeps its file name and is recomputed into it (`store.load_case` compares the full spec).
    """
    digest = hashlib.sha1(json.dumps({k: v for k, v in spec.items() if k != "code"}, sort_keys=True,
                                     default=str).encode()).hexdigest()[:12]
    phase = spec.get("phase", "-")
    ph = "data" if phase is None else (phase if isinstance(phase, str) else f"{phase:.6g}")
    return f"{spec['kind']}_v{spec['speed_kmh']:.6g}_s{spec['s0']:.6g}_p{ph}_{digest}"


@lru_cache(maxsize=8)
def _parameters(overrides_json: str):
    from ..parameters import load_parameters

    overrides = json.loads(overrides_json)
    return load_parameters(None, overrides=overrides or None)


def parameters_of(overrides: dict | None):
    """The parameter set of a case: the default data with the overrides (cached per process)."""
    return _parameters(json.dumps(overrides or {}, sort_keys=True))


def model_of(spec: dict):
    """The `DriveModel` at the case's operating point (and fault phase for a load case).

    Made from the parts of the earlier cases of the process on the same parameter set that do not
    depend on the operating point (`shared.drive_at`), unless sharing is off.
    """
    from .shared import drive_at

    return drive_at(parameters_of(spec["overrides"]), spec["s0"], spec["speed_kmh"] / 3.6, spec.get("phase"))


def load_overrides(path: str | Path | None) -> tuple[dict | None, str]:
    """A parameter file as the nested override dict sent to the workers (validated here first)."""
    if path is None:
        return None, "default"
    from ..parameters import load_parameters

    from ..parameters.load import read_parameter_file

    p = Path(path)
    raw = read_parameter_file(p)  # read once: what is checked is what travels to the workers
    params = load_parameters(None, overrides=raw)  # ParameterError names the key
    return raw, params.meta.name
