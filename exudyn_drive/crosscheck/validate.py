"""Cross-validation of the Exudyn model against the matrix reference.

(a) Exudyn's own linearization (`ComputeLinearizedSystem`) against the matrix model's M, B, K
    mapped into Exudyn's coordinates, and Exudyn's damped eigenvalues
    (`ComputeODE2Eigenvalues(computeComplexEigenvalues=True)`) against
    `analysis.modes.damped_modes` (matched one to one by a minimum-cost assignment; the rigid-body
    mode by its own criterion: |lambda| below the rigid-mode threshold of `analysis.modes`).
(b) time responses against the exact propagator (`simulate(model, "matrix", ...)`, output every 1e-4 s): the linear
    mesh (max difference over [0, t_end] relative to the signal's peak, at h; plus the Richardson
    extrapolation from h and h/2, which removes the integrator's O(h^2) error and so measures the
    model difference itself), and the backlash mesh (first mesh opening within one step, peaks of
    the four paper signals within 0.5 %).
(c) the inventory of the Exudyn model (items by type).

Diagnostics (not checks): the rigid-body variant (stator and rings as `ObjectRigidBody`)
measured against the same reference; see `diagnostics` in the report.
"""
from __future__ import annotations

import contextlib
import io
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..analysis.modes import RIGID_TOL_HZ, damped_modes
from ..api import simulate
from ..drive.model import DriveModel
from ..files import write_atomic
from .report import report_head
from ..multibody.system import build_exudyn
from ..multibody.solve import static_residual
from ..plots import PAPER_FIGURES

PAPER_SIGNALS = tuple(sig for sig, _ in PAPER_FIGURES.values())
TOL_MATRIX = 1e-12  # relative to the largest entry of each matrix
TOL_EIG = 1e-8
TOL_LINEAR = 1e-5
TOL_PEAK = 5e-3


def _check(quantity: str, value: float, tol: float, gates: bool = True, **extra) -> dict:
    """One check; ``gates`` False marks an informational one that does not decide pass/fail."""
    return {"quantity": quantity, "max_rel_diff": float(value), "tolerance": float(tol),
            "pass": bool(np.isfinite(value) and value <= tol), "gates": gates, **extra}


def linearization_checks(model: DriveModel) -> tuple[list[dict], dict]:
    """(a): matrices and damped eigenvalues of Exudyn's linearization at the static state."""
    drive = build_exudyn(model, mesh="linear")
    with contextlib.redirect_stdout(io.StringIO()):
        M, K, D = (np.asarray(A) for A in drive.mbs.ComputeLinearizedSystem())
        lam_e = np.asarray(drive.mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True,
                                                             useAbsoluteValues=False)[0], dtype=complex)
    checks = []
    for name, A, R in (("mass matrix M", M, model.M), ("stiffness matrix K", K, model.K),
                       ("damping matrix D (= B_Sigma)", D, model.B)):
        Rm = drive.matrix_to_exudyn(R)
        checks.append(_check(f"linearization: {name} vs matrix model (max |diff| / max |entry|)",
                             np.abs(A - Rm).max() / np.abs(Rm).max(), TOL_MATRIX))
    lam_m = np.array([m.eigenvalue for m in damped_modes(model)])
    rigid_tol = 2 * np.pi * RIGID_TOL_HZ
    keep = lam_e[lam_e.imag >= -1e-9 * np.maximum(1.0, np.abs(lam_e))]
    rig_m, rig_e = np.abs(lam_m) < rigid_tol, np.abs(keep) < rigid_tol
    a, b = lam_m[~rig_m], keep[~rig_e]
    cost = np.abs(a[:, None] - b[None, :]) / np.abs(a)[:, None]
    rows, cols = linear_sum_assignment(cost)
    rel = cost[rows, cols]
    worst = int(np.argmax(rel))
    complete_match = len(rows) == len(a) == len(b)  # every eigenvalue of each side has its partner
    checks.append(_check("damped eigenvalues (Exudyn ComputeODE2Eigenvalues vs damped_modes), matched, "
                         "|diff| / |lambda|", rel.max() if complete_match else np.inf, TOL_EIG,
                         matched=int(len(rows)), of=int(len(a)), exudyn=int(len(b)),
                         worst_eigenvalue=[float(a[rows[worst]].real), float(a[rows[worst]].imag)]))
    n_rig = int(rig_m.sum())
    checks.append(_check(f"rigid-body mode: |lambda| of Exudyn's {int(rig_e.sum())} (matrix model: {n_rig}) "
                         f"near-zero eigenvalue(s) in units of the threshold 2 pi {RIGID_TOL_HZ} Hz",
                         (np.abs(keep[rig_e]).max() / rigid_tol) if rig_e.sum() == n_rig else np.inf, 1.0))
    info = {"n_eigenvalues_exudyn": int(lam_e.size), "n_matched": int(len(rows)),
            "lowest_oscillatory_hz": None}
    osc = a[a.imag > 1e-9 * np.abs(a)]
    if osc.size:
        lo = osc[np.argmin(osc.imag)]
        j = cols[list(rows).index(int(np.nonzero(a == lo)[0][0]))]
        info["lowest_oscillatory_hz"] = {"matrix": [lo.real / (2 * np.pi), lo.imag / (2 * np.pi)],
                                         "exudyn": [b[j].real / (2 * np.pi), b[j].imag / (2 * np.pi)]}
    return checks, {"inventory": drive.inventory, "item_roles": dict(drive.item_roles), **info}


def _signal_error(run, ref, name: str) -> float:
    n = min(run.t.size, ref.t.size)
    a, b = run.signal(name).values[:n], ref.signal(name).values[:n]
    return float(np.abs(a - b).max() / np.abs(b).max())


def validate(model: DriveModel, out_dir: str | Path | None = None, t_end: float = 0.2, h: float = 1e-5,
             output_step: float = 1e-4, diagnostics: bool = True, bodies: str = "full") -> dict:
    """Run checks (a)-(c); write report.md, report.json and overlay plots to out_dir if given.
    ``bodies="ffrf"``: the finite-rotation drive's checks instead (`validate_ffrf`)."""
    if bodies == "ffrf":
        from .validate_ffrf import validate_ffrf

        return validate_ffrf(model, out_dir=out_dir, t_end=t_end, h=h, output_step=output_step)
    wall0 = time.perf_counter()
    checks, lin_info = linearization_checks(model)
    timings = {}

    # (b1) linear mesh
    ref_lin = simulate(model, "matrix", "linear", t_end, output_step, solver="exact")
    lin = simulate(model, "exudyn", "linear", t_end, output_step, h=h)
    lin2 = simulate(model, "exudyn", "linear", t_end, output_step, h=h / 2)
    timings["linear_run_s"] = lin.wall_time_s
    ok = lin.complete and lin2.complete
    for name in PAPER_SIGNALS:
        e1 = _signal_error(lin, ref_lin, name) if ok else np.inf
        # informational: generalized-alpha's own O(h^2) error at h (3e-4 for the ring torsion at 1e-5 s,
        # falling 4x per halving); the model difference is measured by the Richardson check below
        checks.append(_check(f"linear mesh response at h = {h:g} s: {name}, max |diff| / peak (integrator "
                             "error included; informational)", e1, TOL_LINEAR, gates=False))
    for name in PAPER_SIGNALS:
        if ok:
            e1, e2 = _signal_error(lin, ref_lin, name), _signal_error(lin2, ref_lin, name)
            a, b, r = lin.signal(name).values, lin2.signal(name).values, ref_lin.signal(name).values
            n = min(a.size, b.size, r.size)
            rich = (4 * b[:n] - a[:n]) / 3
            er = float(np.abs(rich - r[:n]).max() / np.abs(r[:n]).max())
            checks.append(_check(f"linear mesh response, Richardson extrapolation from h and h/2 (removes the "
                                 f"integrator's O(h^2) error): {name}", er, TOL_LINEAR,
                                 error_ratio_h_over_h2=e1 / e2 if e2 > 0 else None))
        else:
            checks.append(_check(f"linear mesh response, Richardson: {name}", np.inf, TOL_LINEAR))

    # (b2) backlash mesh
    ref_bl = simulate(model, "matrix", "backlash", t_end, output_step, solver="exact")
    bl = simulate(model, "exudyn", "backlash", t_end, output_step, h=h, mesh_law="symbolic")
    timings["backlash_run_symbolic_s"] = bl.wall_time_s
    t_ref = ref_bl.event_summary()["first_mesh_opening_s"]
    t_exu = bl.info.get("first_mesh_opening_step_s")
    if t_ref is None and t_exu is None:
        d_open = 0.0
    elif t_ref is None or t_exu is None:
        d_open = np.inf
    else:
        d_open = abs(t_exu - t_ref) / h
    checks.append(_check("backlash: first mesh opening time, |t_exudyn - t_exact| in steps h", d_open, 1.0,
                         t_exact=t_ref, t_exudyn=t_exu))
    for name in PAPER_SIGNALS:
        if bl.complete:
            a, r = bl.signal(name).values, ref_bl.signal(name).values
            pa, pr = float(np.max(np.abs(a))), float(np.max(np.abs(r)))
            val = abs(pa - pr) / pr
        else:
            val, pa, pr = np.inf, None, None
        checks.append(_check(f"backlash: peak of {name}, |peak_exudyn - peak_exact| / peak_exact", val, TOL_PEAK,
                             peak_exudyn=pa, peak_exact=pr))
    report = {"checks": checks, "inventory": lin_info["inventory"],
              "operating_point": {"s0": model.s0, "speed_kmh": model.speed * 3.6,
                                  "N0": model.params.operating_point.N0},
              "parameters": model.params.meta.name, "h": h, "t_end": t_end,
              "item_roles": lin_info["item_roles"],
              "eigen": {k: v for k, v in lin_info.items() if k not in ("inventory", "item_roles")},
              "event_summary": {"exact": ref_bl.event_summary(), "exudyn": bl.event_summary()},
              "timings": timings, "passed": all(c["pass"] for c in checks if c["gates"])}
    if diagnostics:
        report["diagnostics"] = rigid_body_diagnostics(model, ref_lin, t_end=min(t_end, 0.02), h=h,
                                                       output_step=output_step)
    report["wall_time_s"] = time.perf_counter() - wall0
    if out_dir is not None:
        write_report(report, Path(out_dir), runs={"linear": (lin, ref_lin), "backlash": (bl, ref_bl)})
    return report


def rigid_body_diagnostics(model: DriveModel, ref_lin, t_end: float, h: float, output_step: float) -> dict:
    """The ObjectRigidBody variants against the linear reference (geometric nonlinearity)."""
    out = {"t_end": t_end}
    ref = simulate(model, "matrix", "linear", t_end, output_step, solver="exact")
    for label, kw in (("rings as ObjectRigidBody", {"rings": "rigid"}),
                      ("stator and rings as ObjectRigidBody", {"rings": "rigid", "stator": "rigid"})):
        drive = build_exudyn(model, mesh="linear", **kw)
        with contextlib.redirect_stdout(io.StringIO()):
            res = static_residual(drive)
        r = simulate(model, "exudyn", "linear", t_end, output_step, h=h, **kw)
        out[label] = {"static_residual_rel": res,
                      **{name: _signal_error(r, ref, name) for name in PAPER_SIGNALS}}
    q = model.static_state
    out["static_stator_rotation_rad"] = {"phi_20": float(q[112]), "theta_20": float(q[113]), "psi_20": float(q[114])}
    return out


def write_report(report: dict, out: Path, runs: dict) -> None:
    from ..plots import time_figure

    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "report.json", json.dumps(report, indent=2, default=float))
    lines = report_head(report, "Exudyn model vs matrix reference", ("quantity", "max rel diff"))
    lines += ["", "Checks marked 'gates: no' are informational: the linear response at the integrator's own "
              "step includes generalized-alpha's O(h^2) discretization error; the Richardson rows remove "
              "it and measure the difference of the two models."]
    lines += ["", "## Inventory", "", "| Exudyn item type | count |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in report["inventory"].items()]
    lines += ["", "## What each part of the drive is in Exudyn", "", "| drive component | Exudyn item |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in report.get("item_roles", {}).items()]
    lines += ["", "Couplings whose point lies off the node are ObjectGenericODE2 coupling elements with the "
              "Coupling's own D^T K D (a connector between node markers would act at the nodes: 2.4 % wrong "
              "stiffness), and the stator and rings are small-rotation rigid bodies; docs/model.md sect. 13."]
    if "diagnostics" in report:
        lines += ["", "## Diagnostics: the ObjectRigidBody variants (not checks)", "",
                  "```", json.dumps(report["diagnostics"], indent=2, default=float), "```"]
    write_atomic(out / "report.md", "\n".join(lines) + "\n")
    for case, (run, ref) in runs.items():
        for stem, (sig, title) in PAPER_FIGURES.items():
            time_figure([run, ref], sig, f"{title} ({case} mesh)", out / "figures" / f"{case}_{stem}.png")
