"""Operating-point studies: the stability map, the dynamic-load map, the Fig. 8 study, and the sweep behind the maps.

- `cases`: the operating points (`Case`, `grid`) and what each computes (`SweepConfig`), as one
  JSON description per case (`case_spec`, `case_id`).
- `executors`: where the cases run (this process, a local process pool, Dask distributed).
- `store`: one JSON per finished case, the CSV tables.
- `sweep`: `run_sweep(cases, config, evaluate, out_dir)`: restartable, gathers one CSV.
- `loadmap`: peaks of the drive's loads and the mesh events over (v, s0, phase), worst cases;
  its case evaluator `evaluate_load`.
- `stability`: largest real part of the damped eigenvalues over (v, s0), the adhesion maximum
  s_max(v) drawn, the unstable region marked; its case evaluator `evaluate_stability`.
- `mapplot`: the heat maps both maps draw.
- `throughput`: cases per second of a load sweep (`sweep_throughput`, the benchmark's sweep rows).
- `condensation`: the Fig. 8 study, error (39) against the number of master modes.
- `options`, `cli_entry`: the command-line vocabulary and the ``sweep``, ``load-map`` and
  ``stability-map`` commands.
"""
from .cases import Case, SweepConfig, grid
from .sweep import SweepReport, run_sweep

__all__ = ["Case", "SweepConfig", "SweepReport", "grid", "run_sweep"]
