"""`exudyn-drive validate --bodies ffrf`: the finite-rotation drive checked and measured (docs/ffrf.md).

(a) steady rolling without the fault: the spins and the mesh force stay at their steady values
    (max relative drift over t_end, gate 1e-6);
(b) small fault (the torque's change scaled by 1e-3): the deviation from steady rolling (the fault
    run minus a steady run at the same step, so any residual drift cancels), scaled back, against
    the matrix model reduced on the same component modes, with the paper's gearbox wheel coupled to
    the stator's turn and the gyroscopic terms at the rolling spins (`ffrf_reference`): the four
    paper signals (the mesh force minus its static value), their miss at the data's load (Richardson
    from h and h/2) and extrapolated to zero static load from a second load (s0 / 4): the FFRF moves
    about the loaded drive, the matrix model about the unloaded one, so the miss has a part of first
    order in the static load (measured by the stator's static turn, proportional to the load at fixed
    data); the zero-load miss within 1e-3 (gate);
(c) the full short circuit against the linear models: peaks, RMS differences, first opening and
    impact counts (informational: it is the measurement, `ffrf_table`);
(d) the mesh stiffness varying over the tooth pitch: the gear-force spectrum of the fault, the
    mesh-frequency line z_P Omega_R / 2 pi and its sidebands, and the clean line and its harmonics in
    steady rolling (informational).
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..analysis.signals import derived_signals
from ..drive import dofs
from ..drive.model import DriveModel, static_state
from ..files import write_atomic
from ..multibody.ffrf.run import run_ffrf
from ..plots import PAPER_FIGURES
from ..reference.exact import propagate_exact
from .ffrf_reference import comparison_system
from .report import report_head
from .ffrf_table import comparison_table, spectrum_lines, steady_mesh_line

PAPER_SIGNALS = tuple(sig for sig, _ in PAPER_FIGURES.values())
TOL_DRIFT = 1e-6
TOL_SMALL = 1e-3
SMALL_SCALE = 1e-3
LOW_LOAD_S0 = 0.25  # (b): the second load's s0 / the data's s0 (the static turn 9.6 / 21.5 mrad)
VARIATION = 0.05  # amplitude of k_G(theta) for (d): a few per cent for a helical pair (label E)


def _check(quantity: str, value: float, tol: float, gates: bool = True, **extra) -> dict:
    return {"quantity": quantity, "max_rel_diff": float(value), "tolerance": float(tol),
            "pass": bool(np.isfinite(value) and value <= tol), "gates": gates, **extra}


def _start_summary(start: dict) -> dict:
    """What the report says of the start: the static solve and the relative equilibrium, without histories."""
    keep = ("converged", "h_s", "spectral_radius", "iterations", "jacobians", "acceleration_residual_start",
            "acceleration_residual", "algebraic_residual",
            "rolling_accelerations_max", "spin_states_rad_s", "seconds")
    return {"static_converged": start.get("static", {}).get("converged"), **{k: start[k] for k in keep if k in start}}


def dynamic_signals(model: DriveModel, t, dq, dqd) -> dict[str, np.ndarray]:
    """The paper signals of a deviation (dq, dqd) from the static state, linear mesh; the mesh force minus
    its static value."""
    q_st = model.static_state[:, None]
    sig = {s.name: s.values for s in derived_signals(model, t, q_st + dq, dqd, backlash=False)}
    sig["gear_mesh_force"] = sig["gear_mesh_force"] - model.mesh.k_G * model.delta_static
    return sig


def check_steady(model: DriveModel, t_end: float, h: float, output_step: float, **kw):
    """(a): a run without the fault; returns (checks, run)."""
    r = run_ffrf(model, t_end=t_end, h=h, output_step=output_step, fault=False, **kw)
    ex = r.exudyn_signals
    checks = []
    for name, label in (("rotor_speed", "rotor spin"), ("wheelset_speed", "wheelset spin"),
                        ("gear_mesh_force", "mesh force")):
        v = ex[name]
        drift = float(np.abs(v / v[0] - 1.0).max()) if r.complete else np.inf
        checks.append(_check(f"(a) steady rolling {t_end:g} s: {label}, max |x(t) / x(0) - 1|", drift, TOL_DRIFT,
                             start_value=float(v[0])))
    return checks, r


def small_deviation(model: DriveModel, t_end: float, h: float, output_step: float, steady=None, **kw):
    """(t, dq, dqd, fault run, steady run): the small fault's deviation from steady rolling, scaled back."""
    fault = run_ffrf(model, t_end=t_end, h=h, output_step=output_step, torque_scale=SMALL_SCALE, **kw)
    if steady is None:
        steady = run_ffrf(model, t_end=t_end, h=h, output_step=output_step, fault=False, **kw)
    n = min(fault.t.size, steady.t.size)
    return (fault.t[:n], (fault.q[:, :n] - steady.q[:, :n]) / SMALL_SCALE,
            (fault.qd[:, :n] - steady.qd[:, :n]) / SMALL_SCALE, fault, steady)


def reference_signals(model: DriveModel, bodies, t_end: float, output_step: float, dK: np.ndarray | None = None):
    """The small fault on the matrix model reduced on the FFRF's component modes: (t, signals); ``dK``: a stiffness
    added to its K (the static state moved with it), as validation/ffrf_load_stiffness.py does."""
    system = comparison_system(model, "linear", bodies)
    if dK is not None:
        system = replace(system, K=system.K + dK)
        system = replace(system, y0=static_state(system.M, system.K, system.f_static, system.rigid_mode))
    ref = propagate_exact(system, t_end, output_step)
    q_ref, qd_ref = system.basis @ ref.y, system.basis @ ref.yd
    return ref.t, dynamic_signals(model, ref.t, q_ref - q_ref[:, :1], qd_ref)


def static_turn(model: DriveModel) -> float:
    """|rotation vector| of the stator in the static state [rad] (21.5 mrad on the default data)."""
    s = dofs.node_start(20)
    return float(np.linalg.norm(model.static_state[s + 3:s + 6]))


def check_small(model: DriveModel, t_end: float, h: float, output_step: float, steady_h, **kw):
    """(b): the small fault at h and h/2 against the reduced matrix model, at the data's load and at the load of
    s0 / 4, extrapolated to zero static load; returns (checks, info).

    The FFRF moves about the loaded drive (the stator turned by its static rotation, the shafts deflected), the
    matrix model about the unloaded one, so their difference has a part of first order in the static load. It is
    measured by the same check at a second load (s0 / 4: the static turn 9.6 instead of 21.5 mrad on the default
    data) and removed by linear extrapolation in the static turn; the gate applies to the extrapolated miss."""
    runs = {hh: small_deviation(model, t_end, hh, output_step, steady, **kw)
            for hh, steady in ((h, steady_h), (h / 2, None))}
    bodies = runs[h][3].drive.bodies
    t_ref, s_ref = reference_signals(model, bodies, t_end, output_step)
    n = min(t_ref.size, runs[h][0].size, runs[h / 2][0].size)
    t = runs[h][0][:n]
    s_ref = {k: v[:n] for k, v in s_ref.items()}
    s1 = dynamic_signals(model, t, runs[h][1][:, :n], runs[h][2][:, :n])
    s2 = dynamic_signals(model, t, runs[h / 2][1][:, :n], runs[h / 2][2][:, :n])
    low = DriveModel.build(model.params, s0=model.s0 * LOW_LOAD_S0, speed=model.speed)
    t_lo, dq_lo, dqd_lo, f_lo, _ = small_deviation(low, t_end, h, output_step, **kw)
    tr_lo, sr_lo = reference_signals(low, f_lo.drive.bodies, t_end, output_step)
    m = min(t_lo.size, tr_lo.size)
    s_lo = dynamic_signals(low, t_lo[:m], dq_lo[:, :m], dqd_lo[:, :m])
    turn, turn_lo = static_turn(model), static_turn(low)
    checks = []
    info = {"t_end": t_end, "scale": SMALL_SCALE, "signals": {},
            "static_turn_rad": turn, "low_load": {"s0": low.s0, "static_turn_rad": turn_lo}}
    for name in PAPER_SIGNALS:
        peak = float(np.abs(s_ref[name]).max())
        e1 = float(np.abs(s1[name] - s_ref[name]).max() / peak)
        e2 = float(np.abs(s2[name] - s_ref[name]).max() / peak)
        er = float(np.abs((4 * s2[name] - s1[name]) / 3 - s_ref[name]).max() / peak)
        e_lo = float(np.abs(s_lo[name] - sr_lo[name][:m]).max() / np.abs(sr_lo[name][:m]).max())
        slope = (e1 - e_lo) / (turn - turn_lo)
        e0 = e1 - slope * turn
        checks.append(_check(f"(b) small fault x {SMALL_SCALE:g}, scaled back, vs the reduced matrix model at h = "
                             f"{h:g} s: {name}, max |diff| / peak (informational)", e1, TOL_SMALL, gates=False))
        checks.append(_check(f"(b) small fault at the data's load, Richardson from h and h/2: {name}, max |diff| / "
                             f"peak (informational: it contains the static load's first-order term)", er, TOL_SMALL,
                             gates=False, error_h=e1, error_h2=e2, peak=peak))
        checks.append(_check(f"(b) small fault extrapolated to zero static load (the data's load and s0 x "
                             f"{LOW_LOAD_S0:g}, at h): {name}, max |diff| / peak", abs(e0), TOL_SMALL,
                             slope_per_rad_of_static_turn=slope, error_low_load=e_lo))
        info["signals"][name] = {"peak_reference": peak, "error_h": e1, "error_h2": e2, "error_richardson": er,
                                 "error_low_load_h": e_lo, "slope_per_rad": slope, "error_zero_load": e0}
    info["series"] = {"t": t, "reference": s_ref, "h": s1, "h2": s2}
    return checks, info


def validate_ffrf(model: DriveModel, out_dir: str | Path | None = None, t_end: float = 0.2, h: float = 1e-5,
                  output_step: float = 1e-4, parts: str = "abcd",
                  ffrf_modes=None, variation: float = VARIATION) -> dict:
    """Checks (a), (b), measurements (c), (d); write report.md, report.json and figures to out_dir if given."""
    wall0 = time.perf_counter()
    kw = {"ffrf_modes": ffrf_modes}
    checks, report = [], {"parameters": model.params.meta.name, "h": h, "t_end": t_end,
                          "operating_point": {"s0": model.s0, "speed_kmh": model.speed * 3.6}}
    steady = None
    if "a" in parts or "b" in parts:
        c, steady = check_steady(model, t_end, h, output_step, **kw)
        checks += c if "a" in parts else []
        report["steady"] = {"start": _start_summary(steady.info["ffrf"]["start"]), "spins": steady.info["ffrf"]["spins_rad_s"],
                            "modes": steady.info["ffrf"]["modes"], "solve_s": steady.info["solve_s"],
                            "newton_per_step": steady.info.get("newtonStepsCount", 0) / max(1, round(t_end / h))}
    if "b" in parts:
        c, info = check_small(model, t_end, h, output_step, steady, **kw)
        checks += c
        report["small_fault"] = {k: v for k, v in info.items() if k != "series"}
        report["_small_series"] = info["series"]
    runs = {}
    if "c" in parts or "d" in parts:
        runs["ffrf"] = run_ffrf(model, t_end=t_end, h=h, output_step=output_step, **kw)
    if "c" in parts:
        table, more = comparison_table(model, runs["ffrf"], t_end, h, output_step, **kw)
        report["comparison"] = table
        runs.update(more)
    if "d" in parts:
        p = model.params
        mv = DriveModel.build(replace(p, gear=replace(p.gear, k_G_variation=variation)), s0=model.s0, speed=model.speed)
        runs["ffrf_variation"] = run_ffrf(mv, t_end=t_end, h=h, output_step=output_step, **kw)
        report["mesh_variation"] = spectrum_lines(runs["ffrf"], runs["ffrf_variation"], variation)
        runs["ffrf_variation_steady"] = run_ffrf(mv, t_end=t_end, h=h, output_step=output_step, fault=False, **kw)
        report["mesh_variation"]["steady"] = steady_mesh_line(runs["ffrf_variation_steady"], variation)
    report["checks"] = checks
    report["passed"] = all(c["pass"] for c in checks if c["gates"])
    report["wall_time_s"] = time.perf_counter() - wall0
    if out_dir is not None:
        write_report(report, Path(out_dir), runs)
    report.pop("_small_series", None)
    return report


def write_report(report: dict, out: Path, runs: dict) -> None:
    from .ffrf_table import table_markdown, write_figures

    out.mkdir(parents=True, exist_ok=True)
    series = report.pop("_small_series", None)
    write_atomic(out / "report.json", json.dumps(report, indent=2, default=float))
    write_signals(runs, out / "signals.npz")
    lines = report_head(report, "The finite-rotation drive (FFRF) checked and measured",
                        ("check", "value"))
    lines += table_markdown(report)
    write_atomic(out / "report.md", "\n".join(lines) + "\n")
    write_figures(report, runs, series, out / "figures")


def write_signals(runs: dict, path: Path) -> None:
    """Every run's time and paper signals (``<run>__t``, ``<run>__<signal>``) for later comparisons."""
    from ..files import atomic_path
    from .ffrf_table import signals_of

    arrays = {}
    for key, r in runs.items():
        arrays[f"{key}__t"] = r.t
        arrays.update({f"{key}__{k}": v for k, v in signals_of(r).items()})
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)
