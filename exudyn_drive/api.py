"""The public entry points, one import away: parameters, model, simulation on either engine."""
from __future__ import annotations

from .drive.model import DriveModel
from .parameters import data_file, load_parameters
from .results import RunResult

ENGINES = ("exudyn", "matrix")


def simulate(model: DriveModel, engine: str = "exudyn", mesh: str = "backlash", t_end: float = 0.2,
             output_step: float = 1e-4, **options) -> RunResult:
    """Simulate the short circuit of ``model`` on one engine; the same `RunResult` either way.

    matrix options: solver ("exact" | "implicit"), modes (condensed model), h_implicit.
    exudyn options: h (time step, default 1e-5), mesh_law ("symbolic" | "python"), creep
    ("linear" | "nonlinear"), and the others of `multibody.solve.run_exudyn`.
    """
    if engine == "matrix":
        from .reference.run import run_matrix

        return run_matrix(model, mesh=mesh, t_end=t_end, h=output_step, **options)
    if engine == "exudyn":
        from .multibody.solve import run_exudyn

        return run_exudyn(model, mesh=mesh, t_end=t_end, output_step=output_step, **options)
    raise ValueError(f"engine = {engine!r}: expected one of {ENGINES}")


def paper_case(params=None, **changes) -> DriveModel:
    """The drive at the operating point of its data (the default data: the paper's s0 = 0.005, 200 km/h,
    N0 = 1e5 N); ``changes`` are passed to `DriveModel.build` (s0, speed [m/s], phase)."""
    params = params or load_parameters()
    return DriveModel.build(params, **changes)


__all__ = ["DriveModel", "RunResult", "data_file", "load_parameters", "paper_case", "simulate"]
