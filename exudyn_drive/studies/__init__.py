"""Operating-point studies: the stability map, the dynamic-load map and the sweep engine behind them.

- `sweep`: runs a grid of cases (speed x creepage x fault phase) on an existing executor
  (`concurrent.futures.ProcessPoolExecutor` locally, Dask distributed across machines), writes
  one JSON per finished case, restarts where a killed sweep stopped, gathers one CSV.
- `stability`: largest real part of the damped eigenvalues over (v, s0), the adhesion maximum
  s_max(v) drawn, the unstable region marked.
- `loadmap`: peaks of the drive's loads and the mesh events over (v, s0, phase), worst cases.
- `cli_entry.add_commands(subparsers)`: the ``sweep``, ``stability-map`` and ``load-map`` commands.
"""
from .sweep import Case, SweepConfig, SweepReport, grid, run_sweep, sweep_throughput

__all__ = ["Case", "SweepConfig", "SweepReport", "grid", "run_sweep", "sweep_throughput"]
