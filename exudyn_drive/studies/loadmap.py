"""Dynamic-load map: peaks of the drive's loads and the mesh events over speed x creepage x phase.

Each case simulates the short circuit at (v, s0) with the given fault phase through
`api.simulate` (default: the condensed model with 120 master modes (`cases.DEFAULT_MODES`), the
exact propagator, backlash mesh, 0.2 s, output every 1e-4 s) and records
the peak of |signal| and its time for the gear mesh force, the silent-block forces A, B, C, the
bearing B1/B2 radial forces (dynamic parts), the ring-17/packet torsion, and the disc- and
claw-clutch torques; the dynamic factor peak / |value at t = 0| for the mesh force and the
clutch torques (total quantities); the first mesh-opening time; the numbers of contact losses,
back-flank contacts and impacts (an impact = the gap closing onto a flank, front or back).
The worst case of every quantity over the map is reported with its operating point.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from ..api import simulate, simulate_signals
from ..drive.gear import GAP
from ..errors import DriveInputError, is_interruption
from ..files import output_lock, save_figure_atomic
from .cases import Case, SweepConfig, check_case, grid, model_of, parameters_of
from .mapplot import adhesion_maximum_curve, grid_of, heatmap, pyplot
from .shared import sharing
from .store import write_csv
from .sweep import SweepReport, run_sweep

DEFAULT_SPEEDS_KMH = (40.0, 80.0, 120.0, 160.0, 200.0)
DEFAULT_S0_RANGE = (0.002, 0.05, 20)  # MIN, MAX, N of the log-spaced creepages
DEFAULT_S0 = tuple(float(x) for x in np.geomspace(*DEFAULT_S0_RANGE))

# (signal, unit, title, is a total quantity: report the dynamic factor too)
QUANTITIES = (
    ("gear_mesh_force", "N", "gear mesh force", True),
    ("silent_block_A_dynamic_force", "N", "dynamic force of silent block A", False),
    ("silent_block_B_dynamic_force", "N", "dynamic force of silent block B", False),
    ("silent_block_C_dynamic_force", "N", "dynamic force of silent block C", False),
    ("bearing_B1_dynamic_radial_force", "N", "dynamic radial force of bearing B1", False),
    ("bearing_B2_dynamic_radial_force", "N", "dynamic radial force of bearing B2", False),
    ("ring_17_packet_dynamic_torsion", "rad", "dynamic torsion ring 17 / packet", False),
    ("disc_clutch_torque", "N m", "disc-clutch torque", True),
    ("claw_clutch_torque", "N m", "claw-clutch torque", True),
)
EVENT_COLUMNS = ("first_mesh_opening [s]", "mesh_contact_losses [-]", "back_flank_contacts [-]", "impacts [-]")
# the columns of a load case's row, in order (`load_metrics`)
LOAD_COLUMNS = (("speed [km/h]", "s0 [-]", "phase_requested [-]", "phase [rad]", "engine [-]", "solver [-]", "mesh [-]",
                 "modes [-]", "t_end [s]", "dmu_ds(s0) [-]", "s_max [-]", "steady_motor_torque [N m]", "complete [-]",
                 "message [-]")
                + tuple(c for n, u, _t, total in QUANTITIES
                        for c in (f"{n}_peak [{u}]", f"{n}_t_peak [s]") + ((f"{n}_dynamic_factor [-]",) if total else ()))
                + ("peaks_at_t_end [-]",) + EVENT_COLUMNS)


def _phase_label(phase) -> str:
    return "data" if phase is None else (phase if isinstance(phase, str) else f"{float(phase):.6g}")


def load_metrics(result, spec: dict) -> dict:
    """One row of the load map from a `RunResult` or a `reference.run.SystemRun` (CSV headers with units)."""
    m = result.model
    t = result.t
    v = m.speed
    row = {"speed [km/h]": spec["speed_kmh"], "s0 [-]": spec["s0"], "phase_requested [-]": _phase_label(spec["phase"]),
           "phase [rad]": m.torque.phase, "engine [-]": result.engine, "solver [-]": result.solver,
           "mesh [-]": result.mesh, "modes [-]": result.modes, "t_end [s]": float(t[-1]),
           "dmu_ds(s0) [-]": float(m.law.dmu_ds(m.s0, v)), "s_max [-]": m.law.maximum(v)[0],
           "steady_motor_torque [N m]": m.torque.M_steady, "complete [-]": int(bool(result.complete)),
           "message [-]": result.message}
    for name, unit, _title, total in QUANTITIES:
        x = np.abs(result.signal(name).values)
        i = int(np.nanargmax(x))
        row[f"{name}_peak [{unit}]"] = float(x[i])
        row[f"{name}_t_peak [s]"] = float(t[i])
        if total:
            row[f"{name}_dynamic_factor [-]"] = float(x[i] / x[0]) if x[0] > 0 else None
    row["peaks_at_t_end [-]"] = sum(row[f"{n}_t_peak [s]"] >= 0.99 * float(t[-1]) for n, *_ in QUANTITIES)
    ev = result.event_summary()
    if result.events is not None:
        impacts = sum(e.before == GAP for e in result.events)
    else:
        r = result.signal("mesh_regime").values.astype(int)
        impacts = int(np.sum((r[:-1] == GAP) & (r[1:] != GAP)))
    row.update({"first_mesh_opening [s]": ev["first_mesh_opening_s"],
                "mesh_contact_losses [-]": int(ev["mesh_contact_losses"]),
                "back_flank_contacts [-]": int(ev["back_flank_contacts"]), "impacts [-]": int(impacts)})
    return row


def simulate_case(spec: dict, formed: bool = True):
    """The `RunResult` of a load case (`cases.case_spec` of kind "load") through `api.simulate`.

    ``formed=False``: through `api.simulate_signals`, the same run; on the matrix engine its
    `reference.run.SystemRun` (q and q' not formed), all that `load_metrics` needs.
    """
    options = {"solver": spec["solver"], "modes": spec["modes"]} if spec["engine"] == "matrix" else {}
    if spec["h"] is not None:  # the integration step of Exudyn or the implicit solver
        options["h"] = spec["h"]
    result = (simulate if formed else simulate_signals)(model_of(spec), engine=spec["engine"], mesh=spec["mesh"],
                                                        t_end=spec["t_end"], output_step=spec["output_step"],
                                                        **options)
    if not result.complete and is_interruption(result.message):  # the sweep's Ctrl-C, not the case's outcome
        raise KeyboardInterrupt(result.message)
    return result


def evaluate_load(spec: dict) -> dict:
    """The sweep's evaluator of a load case: simulate it, return its row (`load_metrics`).

    The run through `api.simulate_signals` (q not formed on the matrix engine): the row of its
    `RunResult` up to rounding (tests/test_loadmap_fast_rows.py)."""
    if spec.get("kind") != "load":
        raise DriveInputError(f"case kind {spec.get('kind')!r}: the load evaluator computes 'load' cases")
    return load_metrics(simulate_case(spec, formed=False), spec)


def evaluate_load_unshared(spec: dict) -> dict:
    """`evaluate_load` with nothing shared between cases (`shared.sharing`): every case set up from scratch."""
    with sharing(False):
        return evaluate_load(spec)


evaluate_load.columns = LOAD_COLUMNS  # results.csv's header, also when no case has a row
evaluate_load_unshared.columns = LOAD_COLUMNS


def worst_cases(rows: list[dict]) -> list[dict]:
    """Per quantity the worst case (largest peak; earliest mesh opening; most impacts) and where.

    Twice: over all points, and over the rising branch of the creep curve (mu'(s0) > 0) only. On
    the falling branch the linearized drive is unstable (`stability`): its peaks there are
    mostly the divergence growing until t_end, not the fault's load (``time of peak`` = t_end).
    """
    rising = [r for r in rows if isinstance(r.get("dmu_ds(s0) [-]"), (int, float)) and r["dmu_ds(s0) [-]"] > 0]
    return ([{"scope [-]": "all points", **w} for w in _worst(rows)]
            + [{"scope [-]": "rising branch mu'(s0) > 0", **w} for w in _worst(rising)])


def _worst(rows: list[dict]) -> list[dict]:
    out = []
    keys = [(f"{n}_peak [{u}]", max, title, f"{n}_t_peak [s]") for n, u, title, _ in QUANTITIES]
    keys += [(f"{n}_dynamic_factor [-]", max, f"{title}: dynamic factor", f"{n}_t_peak [s]")
             for n, _, title, tot in QUANTITIES if tot]
    keys += [("first_mesh_opening [s]", min, "first mesh opening (earliest)", None),
             ("impacts [-]", max, "tooth impacts", None), ("back_flank_contacts [-]", max, "back-flank contacts", None),
             ("mesh_contact_losses [-]", max, "mesh contact losses", None)]
    for key, pick, title, tkey in keys:
        valid = [r for r in rows if isinstance(r.get(key), (int, float)) and np.isfinite(r[key])]
        if not valid:
            out.append({"quantity [-]": key, "description [-]": title, "worst [unit of quantity]": None})
            continue
        w = pick(valid, key=lambda r: r[key])
        out.append({"quantity [-]": key, "description [-]": title, "worst [unit of quantity]": w[key],
                    "speed [km/h]": w["speed [km/h]"], "s0 [-]": w["s0 [-]"],
                    "phase_requested [-]": w["phase_requested [-]"], "phase [rad]": w["phase [rad]"],
                    "time of peak [s]": w.get(tkey) if tkey else None,
                    "peak at t_end [-]": int(bool(tkey) and w.get(tkey, 0) >= 0.99 * w["t_end [s]"])})
    return out


def plot_load_maps(rows: list[dict], params, fig_dir: Path, title_suffix: str) -> list[Path]:
    """One PNG per quantity (one panel per fault phase), the worst case starred, s_max(v) dashed."""
    plt = pyplot()
    phases = list(dict.fromkeys(r["phase_requested [-]"] for r in rows))
    speeds = np.array(sorted({r["speed [km/h]"] for r in rows}))
    curve = adhesion_maximum_curve(params, speeds)
    items = [(f"{n}_peak [{u}]", f"peak of |{title}|", u, n, 1.0) for n, u, title, _ in QUANTITIES]
    items += [("first_mesh_opening [s]", "first mesh opening", "ms", "first_mesh_opening", 1e3),
              ("impacts [-]", "tooth impacts (gap closing on a flank)", "-", "impacts", 1.0)]
    paths = []
    for key, title, unit, stem, scale in items:
        fig, axes = plt.subplots(1, len(phases), figsize=(6.2 * len(phases) + 0.6, 4.6), squeeze=False)
        for ax, ph in zip(axes[0], phases):
            v, s, Z = grid_of(rows, key, **{"phase_requested [-]": ph})
            heatmap(ax, v, s, Z * scale, f"{title} [{unit}]", curve, cmap="magma" if key != "first_mesh_opening [s]"
                    else "viridis_r")
            if np.isfinite(Z).any():
                i, j = np.unravel_index(np.nanargmin(Z) if key == "first_mesh_opening [s]" else np.nanargmax(Z),
                                        Z.shape)
                ax.plot(s[j], v[i], marker="*", ms=14, mfc="cyan", mec="k", ls="none",
                        label=f"worst: {Z[i, j] * scale:.4g} {unit} at {v[i]:g} km/h, s0 = {s[j]:.3g}")
                ax.legend(loc="best", fontsize=7, framealpha=0.8)
            ax.set_title("fault phase: " + {"data": "the data's (short_circuit.phase)"}.get(
                ph, ph if ph == "continuous" else f"{ph} rad"), fontsize=10)
        fig.suptitle(f"{title} over the operating points{title_suffix}")
        fig.tight_layout()
        paths.append(save_figure_atomic(fig, fig_dir / f"load_map_{stem}.png"))
        plt.close(fig)
    return paths


def load_map(speeds_kmh=DEFAULT_SPEEDS_KMH, s0=DEFAULT_S0, phases=(None,), out: str | Path = "out/load_map",
             config: SweepConfig | None = None, workers: int = 1, cluster: str = "local", figures: bool = True,
             progress: bool = True, max_cases: int | None = None, resume: bool = True, retry_incomplete: bool = False,
             log: Callable[[str], None] | None = print) -> tuple[SweepReport, list[Path]]:
    """Run the load sweep; write load_map.csv, worst_cases.csv and figures/load_map_*.png."""
    out = Path(out)
    for c in grid(speeds_kmh, s0, phases):
        check_case(c)  # before the output folder is touched
    with output_lock(out):
        return _load_map(speeds_kmh, s0, phases, out, config or SweepConfig(kind="load"), workers, cluster, figures,
                         progress, max_cases, resume, retry_incomplete, log)


def _load_map(speeds_kmh, s0, phases, out: Path, config: SweepConfig, workers, cluster, figures, progress, max_cases,
              resume, retry_incomplete, log) -> tuple[SweepReport, list[Path]]:
    cases: list[Case] = grid(speeds_kmh, s0, phases)
    rep = run_sweep(cases, config, evaluate_load, out, workers=workers, cluster=cluster, progress=progress,
                    max_cases=max_cases, resume=resume, retry_incomplete=retry_incomplete, log=log)
    rows = rep.rows
    paths = [write_csv(out / "load_map.csv", rows, columns=LOAD_COLUMNS + ("status [-]", "message [-]"))]
    if rows:
        paths.append(write_csv(out / "worst_cases.csv", worst_cases(rows)))
    if figures and rows:
        how = (f"{config.engine} engine, {'full 187 DOF' if config.modes is None else f'{config.modes} modes'}, "
               + (f"{config.solver} solver, " if config.engine == "matrix" else "") + f"{config.mesh} mesh, "
               f"{config.t_end:g} s")
        paths += plot_load_maps(rows, parameters_of(config.overrides), out / "figures",
                                f"\n({config.params_name} data; {how})")
    return rep, paths
