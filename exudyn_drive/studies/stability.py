"""Stability map: the largest real part of the damped eigenvalues of (27) over speed x creepage.

For each operating point (v, s0) the damped eigenvalues of eq. (27) are computed (the method of
`analysis.modes.damped_modes`, full 187-DOF model, the rigid mode's frequency set to exactly 0). One eigenvalue is exactly zero at every
operating point: the rolling angle of the drive chain (the rigid mode psi of K, q = psi, q' = 0);
it is left out. Reported: the largest real part of the rest with its mode, and the least
damping ratio among the oscillatory modes with its label.

The boundary, and why it sits exactly at the adhesion maximum
-------------------------------------------------------------
The creep damping b11 = N0 mu'(s0) / v turns negative past the adhesion maximum s_max(v)
(mu' = 0). What goes unstable first is not an oscillation but the *rolling velocity* of the
drive chain (a real eigenvalue, labelled "overdamped: drive-chain torsion"): the second
eigenvalue of the rigid-mode pair. det(lambda^2 M + lambda B + K) has the root lambda = 0 for
every (v, s0) since K psi = 0; a real root crosses zero where that root becomes double, i.e.
where d det / d lambda at 0 vanishes, which is proportional to psi^T B psi (psi the single null
vector of K). Structural damping (beta K), coupling damping (beta k or eta k / 2 pi f per
principal direction, zero where the stiffness is zero) and mesh damping (b_G c_G c_G^T with
c_G^T psi = 0) do not act on a rigid rolling of the chain, so psi^T B psi = psi^T B_ad psi =
2 r^2 b11 psi_phi,wheel^2 (measured: psi^T (B - B_ad) psi = -1e-15 against 36 for psi^T B_ad psi).
Hence the divergent instability starts *exactly* at mu'(s0) = 0, at every speed, whatever the
structural damping: the grid boundary brackets s_max(v) and a root search of the largest real
part finds s_max to 1e-9-5e-8 relative (tests/test_studies_stability.py).

The oscillatory modes behave as the intuition says: their damping is creep plus structure, so
they go unstable a little *past* s_max, where the negative creep damping outweighs the structural
one. Measured on the default data (`stability_boundary`, root searches): the divergence boundary
equals s_max(v) to 1e-9-5e-8 relative at 40, 80, 120, 160 and 200 km/h; the oscillatory boundary
(least damping ratio = 0; the wheelset's longitudinal bending-z / torsion modes, 20-60 Hz) lies
0.43 % (40 km/h) to 0.61 % (200 km/h) above s_max, far inside one grid step of a 40-point map.
On the 5 x 40 default map, Re > 0 holds exactly at the points with mu'(s0) < 0 (200 of 200).
Far out on the falling branch mu' -> 0 again, and the oscillatory modes regain stability while
the real mode stays (weakly) unstable.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np

from ..analysis.modes import DampedMode, damped_modes
from ..drive.model import DriveModel
from ..errors import DriveInputError
from ..files import output_lock, save_figure_atomic
from .cases import Case, SweepConfig, check_case, grid, model_of, parameters_of
from .mapplot import adhesion_maximum_curve, grid_of, heatmap, pyplot
from .store import write_csv
from .sweep import SweepReport, run_sweep

DEFAULT_SPEEDS_KMH = (40.0, 80.0, 120.0, 160.0, 200.0)
DEFAULT_S0_RANGE = (0.002, 0.1, 40)  # MIN, MAX, N of the log-spaced creepages
DEFAULT_S0 = tuple(float(x) for x in np.geomspace(*DEFAULT_S0_RANGE))


def eigen_summary(model: DriveModel) -> dict:
    """Largest real part (rolling angle excluded) and the least damped oscillatory mode."""
    modes = damped_modes(model)
    rigid = min(range(len(modes)), key=lambda i: abs(modes[i].eigenvalue))  # lambda = 0: the rolling angle
    rest = [m if not m.label.startswith("rigid") else DampedMode(m.eigenvalue, "rolling velocity of the drive chain")
            for i, m in enumerate(modes) if i != rigid]  # the rigid pair's second eigenvalue, near the boundary
    top = max(rest, key=lambda m: m.eigenvalue.real)
    osc = [m for m in rest if m.oscillatory]
    least = min(osc, key=lambda m: m.zeta)
    return {"top": top, "least": least, "n_unstable": sum(m.eigenvalue.real > 0 for m in rest),
            "rigid": modes[rigid]}


def stability_point(model: DriveModel) -> dict:
    """One row of the stability map (CSV headers with units)."""
    v = model.speed
    law = model.law
    s_max, mu_max = law.maximum(v)
    e = eigen_summary(model)
    top, least = e["top"], e["least"]
    return {
        "speed [km/h]": model.speed * 3.6, "s0 [-]": model.s0,
        "mu(s0) [-]": float(law.mu(model.s0, v)), "dmu_ds(s0) [-]": float(law.dmu_ds(model.s0, v)),
        "b11 [N s/m]": model.contacts[0].b11, "s_max [-]": s_max, "mu_max [-]": mu_max,
        "max_real_part [1/s]": top.eigenvalue.real, "max_real_part [Hz]": top.re_hz,
        "max_real_part_freq [Hz]": top.im_hz, "max_real_part_mode [-]": top.label,
        "least_damping_ratio [-]": least.zeta, "least_damped_mode [-]": least.label,
        "least_damped_freq [Hz]": least.im_hz, "least_damped_real_part [1/s]": least.eigenvalue.real,
        "unstable [-]": int(top.eigenvalue.real > 0), "unstable_modes [-]": e["n_unstable"],
        "oscillatory_unstable [-]": int(least.zeta < 0),
        "rolling_angle_eigenvalue [1/s]": abs(e["rigid"].eigenvalue),
    }


def evaluate_stability(spec: dict) -> dict:
    """The sweep's evaluator of a stability case (`cases.case_spec` of kind "stability"): its row."""
    if spec.get("kind") != "stability":
        raise DriveInputError(f"case kind {spec.get('kind')!r}: the stability evaluator computes 'stability' cases")
    return stability_point(model_of(spec))


# the columns of a stability case's row, in order (`stability_point`)
STABILITY_COLUMNS = ("speed [km/h]", "s0 [-]", "mu(s0) [-]", "dmu_ds(s0) [-]", "b11 [N s/m]", "s_max [-]", "mu_max [-]",
                     "max_real_part [1/s]", "max_real_part [Hz]", "max_real_part_freq [Hz]", "max_real_part_mode [-]",
                     "least_damping_ratio [-]", "least_damped_mode [-]", "least_damped_freq [Hz]",
                     "least_damped_real_part [1/s]", "unstable [-]", "unstable_modes [-]", "oscillatory_unstable [-]",
                     "rolling_angle_eigenvalue [1/s]")
evaluate_stability.columns = STABILITY_COLUMNS  # results.csv's header, also when no case has a row


def _real_part(params, speed_kmh: float, s0: float, oscillatory: bool) -> float:
    e = eigen_summary(DriveModel.build(params, s0=s0, speed=speed_kmh / 3.6))
    return -e["least"].zeta if oscillatory else e["top"].eigenvalue.real


def stability_boundary(params, speed_kmh: float, lo: float, hi: float, oscillatory: bool = False,
                       xtol: float = 1e-9) -> float:
    """s0 in (lo, hi) where the largest real part is 0 (oscillatory: where the least damping ratio is 0)."""
    from scipy.optimize import brentq

    return float(brentq(lambda s: _real_part(params, speed_kmh, s, oscillatory), lo, hi, xtol=xtol, rtol=1e-10))


def boundary_rows(rows: list[dict]) -> list[dict]:
    """Per speed: s_max(v), the grid's boundary (first unstable s0, last stable before it, interpolated zero)."""
    out = []
    for v in sorted({r["speed [km/h]"] for r in rows}):
        rs = sorted((r for r in rows if r["speed [km/h]"] == v), key=lambda r: r["s0 [-]"])
        s = np.array([r["s0 [-]"] for r in rs])
        re = np.array([r["max_real_part [1/s]"] for r in rs])
        zeta = np.array([r["least_damping_ratio [-]"] for r in rs])
        row = {"speed [km/h]": v, "s_max [-]": rs[0]["s_max [-]"]}
        for key, z in (("divergence", re), ("oscillatory", -zeta)):
            k = np.nonzero(z > 0)[0]
            if k.size == 0:
                row.update({f"{key}_first_unstable_s0 [-]": None, f"{key}_last_stable_s0 [-]": None,
                            f"{key}_boundary_s0 [-]": None})
                continue
            k = int(k[0])
            prev = s[k - 1] if k > 0 else None
            zb = None
            if prev is not None:  # linear zero of z in log s0
                x0, x1 = math.log(prev), math.log(s[k])
                zb = math.exp(x0 + (x1 - x0) * (-z[k - 1]) / (z[k] - z[k - 1]))
            row.update({f"{key}_first_unstable_s0 [-]": float(s[k]), f"{key}_last_stable_s0 [-]": prev,
                        f"{key}_boundary_s0 [-]": zb})
        out.append(row)
    return out


def plot_stability(rows: list[dict], params, path: Path, title: str) -> Path:
    """Both heat maps (largest real part, least damping ratio), the unstable region hatched."""
    plt = pyplot()
    from matplotlib.colors import SymLogNorm, TwoSlopeNorm
    from matplotlib.patches import Patch

    v, s, re = grid_of(rows, "max_real_part [1/s]")
    _, _, zeta = grid_of(rows, "least_damping_ratio [-]")
    curve = adhesion_maximum_curve(params, v)
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    lim = float(np.nanmax(np.abs(re))) or 1.0
    heatmap(axes[0], v, s, re, "largest real part Re(lambda) [1/s] (rolling angle excluded)", curve,
            cmap="RdBu_r", norm=SymLogNorm(linthresh=max(lim * 1e-3, 1e-3), vmin=-lim, vmax=lim))
    axes[0].set_title("largest real part of the damped eigenvalues")
    zmin, zmax = float(np.nanmin(100 * zeta)), float(np.nanmax(100 * zeta))
    znorm = TwoSlopeNorm(vcenter=0.0, vmin=min(zmin, -1e-3), vmax=max(zmax, 1e-3))
    heatmap(axes[1], v, s, 100 * zeta, "least damping ratio of the oscillatory modes [%]", curve, cmap="RdBu",
            norm=znorm)
    axes[1].set_title("least damped oscillatory mode")
    S, V = np.meshgrid(s, v)
    for ax, z in ((axes[0], re), (axes[1], -zeta)):
        if v.size > 1 and s.size > 1 and np.nanmax(z) > 0:
            ax.contourf(S, V, np.where(z > 0, 1.0, 0.0), levels=[0.5, 1.5], colors="none", hatches=["//"])
            ax.contour(S, V, z, levels=[0.0], colors="k", linewidths=1.2)
        elif s.size > 1:  # one speed: mark unstable cells
            for i, j in zip(*np.nonzero(z > 0)):
                ax.plot(s[j], v[i], "kx", ms=4)
    handles = [plt.Line2D([], [], color="k", ls="--", label="adhesion maximum s_max(v)"),
               Patch(facecolor="none", hatch="//", edgecolor="k", label="unstable (Re > 0)")]
    axes[0].legend(handles=handles, loc="upper right", fontsize=8)
    axes[1].legend(handles=[handles[0], Patch(facecolor="none", hatch="//", edgecolor="k",
                                              label="oscillatory unstable (zeta < 0)")], loc="upper right", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure_atomic(fig, path)
    plt.close(fig)
    return path


def stability_map(speeds_kmh=DEFAULT_SPEEDS_KMH, s0=DEFAULT_S0, out: str | Path = "out/stability",
                  overrides: dict | None = None, params_name: str = "default", workers: int = 1,
                  cluster: str = "local", figures: bool = True, progress: bool = True, max_cases: int | None = None,
                  resume: bool = True, log: Callable[[str], None] | None = print) -> tuple[SweepReport, list[Path]]:
    """Compute the map through the sweep engine; write stability_map.csv, stability_boundary.csv, .png."""
    out = Path(out)
    for c in grid(speeds_kmh, s0):
        check_case(c)  # before the output folder is touched
    with output_lock(out):
        return _stability_map(speeds_kmh, s0, out, overrides, params_name, workers, cluster, figures, progress,
                              max_cases, resume, log)


def _stability_map(speeds_kmh, s0, out: Path, overrides, params_name, workers, cluster, figures, progress, max_cases,
                   resume, log) -> tuple[SweepReport, list[Path]]:
    cases: list[Case] = grid(speeds_kmh, s0)
    config = SweepConfig(kind="stability", modes=None, overrides=overrides, params_name=params_name)
    rep = run_sweep(cases, config, evaluate_stability, out, workers=workers, cluster=cluster, progress=progress,
                    max_cases=max_cases, resume=resume, log=log)
    rows = sorted(rep.rows, key=lambda r: (r["speed [km/h]"], r["s0 [-]"]))
    paths = [write_csv(out / "stability_map.csv", rows, columns=STABILITY_COLUMNS + ("status [-]", "message [-]"))]
    if rows:
        paths.append(write_csv(out / "stability_boundary.csv", boundary_rows(rows)))
    if figures and rows:
        params = parameters_of(overrides)
        n_v, n_s = len({r["speed [km/h]"] for r in rows}), len({r["s0 [-]"] for r in rows})
        paths.append(plot_stability(rows, params, out / "stability_map.png",
                                    f"Stability of the linearized drive, eq. (27) ({params_name} data, "
                                    f"N0 = {params.operating_point.N0:g} N): {n_v} speeds x {n_s} creepages"))
    return rep, paths
