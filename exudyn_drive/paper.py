"""Each number the seed paper reports beside ours: the rows of paper_comparison.md.

Status: ``reproduced`` (our model gives it with the default, physically plausible data),
``calibrated`` (only with the paper_like data, whose changes are labelled C), ``different``
(with the reason).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis.condensation import error_39
from .analysis.modes import damped_modes, lowest_oscillatory, undamped_modes
from .drive import dofs
from .drive.model import DriveModel
from .reference.exact import propagate_exact
from .reference.run import build_system, run_matrix
from .results import RunResult

# The seed paper's sect. 5 and Tab. 1
PAPER = {"n_dof": 187, "blocks": (108, 1, 6, 30, 42), "torque_hz": 90.0, "eig_re_hz": -0.0258, "eig_im_hz": 2.88,
         "zeta": 0.0258 / np.hypot(0.0258, 2.88), "m_suitable": 80, "first_opening_s": 0.08}


@dataclass(frozen=True)
class Row:
    quantity: str
    paper: str
    ours: str
    status: str  # reproduced | calibrated | different
    note: str = ""


def _rms_ratio(a: RunResult, b: RunResult, name: str) -> float:
    x, y = a.signal(name).values, b.signal(name).values
    return float(np.sqrt(np.mean((x - y) ** 2)) / np.sqrt(np.mean(y**2)))


def comparison_rows(default: DriveModel, paper_like: DriveModel, backlash: RunResult, linear: RunResult,
                    condensation_T: float = 0.2) -> list[Row]:
    """The comparison table; backlash/linear are matrix runs of ``default`` over [0, 0.2] s."""
    rows: list[Row] = []
    sizes = tuple(b.size for b in dofs.BLOCKS)
    rows.append(Row("degrees of freedom (Tab. 1)", "187", str(sum(sizes)),
                    "reproduced" if sum(sizes) == PAPER["n_dof"] else "different"))
    rows.append(Row("blocks RM, G, S, H, W (Tab. 1)", "108, 1, 6, 30, 42", ", ".join(map(str, sizes)),
                    "reproduced" if sizes == PAPER["blocks"] else "different"))
    und = undamped_modes(default)
    rows.append(Row("rigid-body modes of (37)", "1 (rolling of the drive chain, implied)", str(und.n_rigid),
                    "reproduced" if und.n_rigid == 1 else "different"))
    t = np.linspace(0.0, 0.2, 200001)
    Mt = default.torque(t)
    crossings = np.count_nonzero(np.diff(np.sign(Mt)) != 0)
    f_torque = crossings / (2 * 0.2)
    rows.append(Row("frequency of the short-circuit torque", "90 Hz", f"{f_torque:.1f} Hz (zero crossings of M(t))",
                    "reproduced" if abs(f_torque - PAPER["torque_hz"]) < 2.5 else "different"))
    left = abs(default.torque(0.2)) / default.torque.M0
    rows.append(Row("motor torque after 0.2 s", "zero", f"{100 * left:.1f} % of M0",
                    "reproduced" if left < 0.05 else "different"))
    low_d = lowest_oscillatory(damped_modes(default))
    rows.append(Row("lowest oscillatory eigenvalue, default data", "-0.0258 +- 2.88i Hz",
                    f"{low_d.re_hz:.4f} +- {low_d.im_hz:.3f}i Hz ({low_d.label})", "different",
                    "the paper's data are unpublished; with plausible data the mode (rotor torsion with stator "
                    "rocking) is stiffer and strongly damped by creep (docs/model.md sect. 9)"))
    low_p = lowest_oscillatory(damped_modes(paper_like))
    ok = abs(low_p.im_hz / PAPER["eig_im_hz"] - 1) < 0.02 and abs(low_p.re_hz / PAPER["eig_re_hz"] - 1) < 0.10
    rows.append(Row("lowest oscillatory eigenvalue, paper_like data", "-0.0258 +- 2.88i Hz",
                    f"{low_p.re_hz:.4f} +- {low_p.im_hz:.3f}i Hz, zeta {100 * low_p.zeta:.2f} %",
                    "calibrated" if ok else "different",
                    "soft torque support C, soft clutch tilting, undamped silent blocks, near-linear creep; "
                    "several values implausible (paper_like_drive.toml says how far)"))
    full = propagate_exact(build_system(default, "linear"), condensation_T, 1e-4)
    sys80 = build_system(default, "linear", modes=PAPER["m_suitable"])
    cond = propagate_exact(sys80, condensation_T, 1e-4)
    err = error_39(full.y, sys80.full(cond.y))
    rows.append(Row("condensation m = 80 suitable (Fig. 8)", "suitable",
                    f"error (39) {err['peak']:.1e} (peak form), {err['paper']:.1e} (printed form), "
                    f"T = {condensation_T:g} s", "reproduced" if err["peak"] < 0.01 else "different"))
    g = backlash.signal("gear_mesh_force").values
    n = 16 * g.size  # zero padding: a 0.3 Hz grid for locating the peaks
    f = np.fft.rfftfreq(n, backlash.t[1] - backlash.t[0])
    spec = np.abs(np.fft.rfft((g - g.mean()) * np.hanning(g.size), n))
    lo, hi = (f > 1) & (f < 40), (f >= 40) & (f < 200)
    f_lo, f_hi = float(f[lo][np.argmax(spec[lo])]), float(f[hi][np.argmax(spec[hi])])
    ok = abs(f_lo - low_d.im_hz) < 1.0 and abs(f_hi - PAPER["torque_hz"]) < 5.0
    rows.append(Row("dominant frequencies of the response (gear force, backlash mesh)",
                    "90 Hz and the lowest eigenfrequency 2.88 Hz",
                    f"{f_hi:.1f} Hz and {f_lo:.2f} Hz (our lowest damped eigenfrequency {low_d.im_hz:.2f} Hz)",
                    "reproduced" if ok else "different",
                    "the torque frequency and the lowest mode dominate, as in the paper; the lowest mode is ours"))
    ev_full = backlash.event_summary()
    r80 = run_matrix(default, "backlash", modes=PAPER["m_suitable"], t_end=float(backlash.t[-1]))
    ev80 = r80.event_summary()
    peak_full = abs(backlash.signal("gear_mesh_force").values).max()
    peak80 = abs(r80.signal("gear_mesh_force").values).max()
    same = (ev80["back_flank_contacts"], ev80["mesh_contact_losses"]) == \
        (ev_full["back_flank_contacts"], ev_full["mesh_contact_losses"])
    rows.append(Row("condensation m = 80 with the backlash mesh", "suitable (the paper's simulations use it)",
                    f"{ev80['back_flank_contacts']} of {ev_full['back_flank_contacts']} back-flank contacts, "
                    f"{ev80['mesh_contact_losses']} of {ev_full['mesh_contact_losses']} contact losses, "
                    f"gear-force peak {100 * (peak80 / peak_full - 1):+.1f} %",
                    "reproduced" if same and abs(peak80 / peak_full - 1) < 0.01 else "different",
                    "error (39) of the linear model does not measure the gap dynamics: the modes that carry the "
                    "mesh's free flight lie above m = 80; m = 120 keeps every back-flank contact, m = 160 every event"))
    first = backlash.event_summary()["first_mesh_opening_s"]
    rows.append(Row("first opening of the gear mesh", "about 0.08 s",
                    "none" if first is None else f"{first:.4f} s", "different",
                    "the oscillating torque (5 x steady, 90 Hz) opens the mesh in its first negative half-wave; "
                    "without it the mesh opens at 0.035 s; no torque data give 0.08 s here (docs/model.md sect. 12)"))
    r9 = _rms_ratio(backlash, linear, "gear_mesh_force")
    r10 = _rms_ratio(backlash, linear, "silent_block_B_dynamic_force")
    p11 = abs(backlash.signal("ring_17_packet_dynamic_torsion").values).max() / \
        abs(linear.signal("ring_17_packet_dynamic_torsion").values).max()
    r12 = _rms_ratio(backlash, linear, "bearing_B2_dynamic_radial_force")
    rows.append(Row("linear vs backlash: gear force differs much (Fig. 9)", "much",
                    f"RMS of the difference / RMS = {r9:.2f}", "reproduced" if r9 > 0.2 else "different"))
    rows.append(Row("linear vs backlash: silent block B differs much (Fig. 10)", "much",
                    f"RMS of the difference / RMS = {r10:.3f}", "reproduced" if r10 > 0.2 else "different",
                    "its dynamic part is the slow unloading of the torque reaction (stator rocking), which the "
                    "mesh hammering does not reach through the stator's inertia"))
    rows.append(Row("linear vs backlash: ring 17 / packet torsion differs less (Fig. 11)", "less",
                    f"peak ratio {p11:.3f} (the peak comes before the first opening)",
                    "reproduced" if abs(p11 - 1) < 0.05 else "different"))
    rows.append(Row("linear vs backlash: bearing B2 differs less than the gear force (Fig. 12)", "less",
                    f"RMS of the difference / RMS = {r12:.2f} against {r9:.2f} for the gear force",
                    "reproduced" if r12 < r9 else "different"))
    return rows


def markdown(rows: list[Row]) -> str:
    lines = ["# The seed paper's numbers beside ours", "",
             "Status: reproduced (default, physically plausible data), calibrated (paper_like data only), "
             "different (with the reason). Model and decisions: docs/model.md.", "",
             "| quantity | paper | ours | status | why / note |", "|---|---|---|---|---|"]
    lines += [f"| {r.quantity} | {r.paper} | {r.ours} | {r.status} | {r.note} |" for r in rows]
    return "\n".join(lines) + "\n"


def default_runs(model: DriveModel, t_end: float = 0.2) -> tuple[RunResult, RunResult]:
    """Matrix-engine backlash and linear runs of the paper's case."""
    return run_matrix(model, "backlash", t_end=t_end), run_matrix(model, "linear", t_end=t_end)
