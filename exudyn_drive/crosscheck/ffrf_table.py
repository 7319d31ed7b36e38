"""(c) and (d) of `validate_ffrf`: the finite-rotation drive against the linear models, and the mesh line.

(c) The full short circuit on the FFRF drive (its own connector and mesh forces) against: the matrix
model (exact propagator, backlash) with and without the gyroscopic terms, with the paper's block-diagonal
M (no gearbox-wheel coupling, `model.gearbox_wheel_coupling` off), the matrix model reduced
on the FFRF's component modes (plain, and with the wheel coupling and rolling spins of
`ffrf_reference`), and the small-rotation Exudyn model with the full mu(s, v) (against the FFRF with
the same creep law). Per signal: peaks, peak difference, RMS of the difference over the RMS of the
linear signal; per run: first mesh opening, contact losses, back-flank contacts. Decomposition rows
isolate single causes: truncation (reduced vs full), the paper's block-diagonal M and the spin of
its gyroscopic terms (corrected vs plain reduced, and each alone on the full model), the gyroscopic
terms (with vs without), the creep law.

(d) The gear-force spectrum (every solver step) with k_G varying over the tooth pitch against the
constant k_G: the line at the mesh frequency z_P Omega_R / (2 pi) and its sidebands at +-90 Hz (the
fault torque) and +-2 x 90 Hz.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..api import simulate
from ..drive.model import DriveModel
from ..multibody.ffrf.run import run_ffrf
from ..plots import PAPER_FIGURES
from ..reference.exact import propagate_exact
from ..reference.system import PiecewiseLinearSystem
from ..results import RunResult
from .ffrf_reference import comparison_system, ritz_basis

PAPER_SIGNALS = tuple(sig for sig, _ in PAPER_FIGURES.values())


def _matrix_run(model: DriveModel, system: PiecewiseLinearSystem, t_end: float, output_step: float,
                label: str) -> RunResult:
    traj = propagate_exact(system, t_end, output_step)
    return RunResult(model=model, engine="matrix", mesh="backlash", solver=f"exact ({label})", t=traj.t,
                     q=system.full(traj.y), qd=system.full(traj.yd), events=traj.events, complete=traj.complete,
                     message=traj.message)


def signals_of(run: RunResult) -> dict[str, np.ndarray]:
    """The paper signals: an FFRF run's own (Exudyn) forces, a linear run's derived signals."""
    if run.exudyn_signals is not None and "rotor_speed" in run.exudyn_signals:
        return {k: run.exudyn_signals[k] for k in PAPER_SIGNALS}
    return {k: run.signal(k).values for k in PAPER_SIGNALS}


def compare(a: RunResult, b: RunResult) -> dict:
    """a against b: per signal peaks and differences, and the mesh events."""
    sa, sb = signals_of(a), signals_of(b)
    n = min(a.t.size, b.t.size)
    out = {"signals": {}, "events": {"a": a.event_summary(), "b": b.event_summary()}}
    for k in PAPER_SIGNALS:
        x, y = sa[k][:n], sb[k][:n]
        px, py = float(np.abs(x).max()), float(np.abs(y).max())
        out["signals"][k] = {"peak_a": px, "peak_b": py, "peak_diff_rel": (px - py) / py,
                             "rms_diff_rel": float(np.sqrt(np.mean((x - y) ** 2)) / np.sqrt(np.mean(y**2)))}
    for e in ("a", "b"):
        out["events"][e].pop("events_located", None)
    return out


def comparison_table(model: DriveModel, ffrf: RunResult, t_end: float, h: float, output_step: float,
                     **kw) -> tuple[dict, dict]:
    """(c): the comparisons and the decomposition rows; returns (table, runs)."""
    bodies = ffrf.drive.bodies
    exact_runs: dict[int, tuple[DriveModel, RunResult]] = {}

    def matrix(m: DriveModel) -> RunResult:
        """The exact full-model run of ``m``, once per drive (`with_switches` returns the drive itself when the
        data already have the switch: the wheel coupling is on in the default data, off in paper_like)."""
        if id(m) not in exact_runs:
            exact_runs[id(m)] = (m, simulate(m, "matrix", "backlash", t_end, output_step, solver="exact"))
        return exact_runs[id(m)][1]

    runs = {
        "ffrf_nonlinear_creep": run_ffrf(model, t_end=t_end, h=h, output_step=output_step, creep="nonlinear", **kw),
        "matrix_gyro": matrix(model),
        "matrix_no_gyro": matrix(model.with_switches(gyroscopic=False)),
        "matrix_reduced": _matrix_run(model, PiecewiseLinearSystem.from_model(model, "backlash").condensed(
            ritz_basis(model, bodies)), t_end, output_step, "FFRF modes"),
        "matrix_reduced_corrected": _matrix_run(model, comparison_system(model, "backlash", bodies), t_end,
                                                output_step, "FFRF modes, wheel coupling, rolling spins"),
        "exudyn_nonlinear_creep": simulate(model, "exudyn", "backlash", t_end, output_step, h=h, creep="nonlinear"),
        "matrix_wheel_coupling": matrix(model.with_switches(gearbox_wheel_coupling=True)),
        "matrix_paper_mass": matrix(model.with_switches(gearbox_wheel_coupling=False)),
        "matrix_rolling_spins": _matrix_run(model, comparison_system(model, "backlash", None, False, True), t_end,
                                            output_step, "rolling spins"),
    }
    rows = {
        "ffrf vs matrix (gyroscopic on)": compare(ffrf, runs["matrix_gyro"]),
        "ffrf vs matrix (gyroscopic off)": compare(ffrf, runs["matrix_no_gyro"]),
        "ffrf vs matrix (the paper's block-diagonal M)": compare(ffrf, runs["matrix_paper_mass"]),
        "ffrf vs matrix on the FFRF modes": compare(ffrf, runs["matrix_reduced"]),
        "ffrf vs matrix on the FFRF modes, wheel coupling, rolling spins": compare(
            ffrf, runs["matrix_reduced_corrected"]),
        "ffrf nonlinear creep vs small-rotation Exudyn nonlinear creep": compare(
            runs["ffrf_nonlinear_creep"], runs["exudyn_nonlinear_creep"]),
        "cause: truncation (matrix on the FFRF modes vs full)": compare(runs["matrix_reduced"], runs["matrix_gyro"]),
        "cause: wheel coupling and rolling spins (corrected vs plain, FFRF modes)": compare(
            runs["matrix_reduced_corrected"], runs["matrix_reduced"]),
        "cause: wheel coupling alone (full matrix model, with vs without)": compare(runs["matrix_wheel_coupling"],
                                                                                    runs["matrix_paper_mass"]),
        "cause: rolling spins alone (full matrix model)": compare(runs["matrix_rolling_spins"], runs["matrix_gyro"]),
        "cause: gyroscopic terms (matrix on vs off)": compare(runs["matrix_gyro"], runs["matrix_no_gyro"]),
        "cause: creep law (FFRF nonlinear vs linear creep)": compare(runs["ffrf_nonlinear_creep"], ffrf),
    }
    return rows, runs


def spectrum(run: RunResult) -> tuple[np.ndarray, np.ndarray]:
    """(f [Hz], amplitude [N]) of the gear force after every step (Hann window, mean removed)."""
    rec = run.drive.hub.recorded()
    F = rec[:, 3]
    dt = float(np.median(np.diff(rec[:, 0])))
    w = np.hanning(F.size)
    A = 2.0 * np.abs(np.fft.rfft((F - F.mean()) * w)) / w.sum()
    return np.fft.rfftfreq(F.size, dt), A


def line_amplitudes(t: np.ndarray, F: np.ndarray, f: float, harmonics=(1, 2, 3)) -> dict[int, float]:
    """Least-squares amplitudes [N] of F(t) at the harmonics k f (mean and lines fitted together): exact for
    a record of any length that holds those lines, where an FFT bin of a short record is not."""
    cols = [np.ones_like(t)]
    for k in harmonics:
        cols += [np.cos(2 * np.pi * k * f * t), np.sin(2 * np.pi * k * f * t)]
    c = np.linalg.lstsq(np.column_stack(cols), F, rcond=None)[0]
    return {k: float(np.hypot(c[1 + 2 * i], c[2 + 2 * i])) for i, k in enumerate(harmonics)}


def steady_mesh_line(run: RunResult, variation: float) -> dict:
    """(d) in steady rolling (no fault): the gear force's lines at the mesh frequency z_P Omega_R / (2 pi) and
    its harmonics with k_G varying, against the variation times the mean force."""
    rec = run.drive.hub.recorded()
    t, F = rec[:, 0], rec[:, 3]
    f_m = float(run.model.params.gear.z_P * np.mean(run.exudyn_signals["rotor_speed"]) / (2 * np.pi))
    amps = line_amplitudes(t, F, f_m)
    mean = float(np.mean(F))
    return {"variation": variation, "mesh_frequency_hz": f_m, "mean_force_N": mean,
            "amplitudes_N": {f"{k} x mesh": a for k, a in amps.items()},
            "first_line_over_variation_times_mean": amps[1] / (variation * mean) if variation else None}


def spectrum_lines(base: RunResult, varied: RunResult, variation: float) -> dict:
    """(d): amplitudes near the mesh frequency and its sidebands, constant and varying k_G."""
    z_P = varied.model.params.gear.z_P
    f_m = float(z_P * np.mean(varied.exudyn_signals["rotor_speed"]) / (2 * np.pi))
    f_fault = varied.model.params.short_circuit.frequency
    out = {"variation": variation, "mesh_frequency_hz": f_m, "fault_frequency_hz": f_fault, "lines": {}}
    for label, run in (("constant k_G", base), ("k_G(theta)", varied)):
        f, A = spectrum(run)
        lines = {}
        for name, fc in (("mesh", f_m), ("mesh - fault", f_m - f_fault), ("mesh + fault", f_m + f_fault),
                         ("mesh - 2 fault", f_m - 2 * f_fault), ("mesh + 2 fault", f_m + 2 * f_fault)):
            band = (f > fc - 25.0) & (f < fc + 25.0)
            k = int(np.argmax(np.where(band, A, -1.0)))
            lines[name] = {"f_hz": float(f[k]), "amplitude_N": float(A[k])}
        out["lines"][label] = lines
    out["mean_force_N"] = float(np.mean(varied.exudyn_signals["gear_mesh_force"]))
    out["peaks"] = compare(varied, base)["signals"]
    out["events"] = {"constant k_G": base.event_summary(), "k_G(theta)": varied.event_summary()}
    return out


def table_markdown(report: dict) -> list[str]:
    lines = []
    if "steady" in report:
        s = report["steady"]
        lines += ["", "## Steady rolling", "", f"start: {s['start']}", f"spins [rad/s]: {s['spins']}",
                  f"component modes: {s['modes']}; Newton iterations per step: {s['newton_per_step']:.2f}"]
    if "comparison" in report:
        lines += ["", "## (c) The full short circuit: finite rotations against the linear models", "",
                  "| comparison (a vs b) | signal | peak a | peak b | peak diff | RMS diff / RMS b |",
                  "|---|---|---|---|---|---|"]
        for row, c in report["comparison"].items():
            for k, v in c["signals"].items():
                lines.append(f"| {row} | {k} | {v['peak_a']:.4g} | {v['peak_b']:.4g} | {100 * v['peak_diff_rel']:+.2f} % "
                             f"| {100 * v['rms_diff_rel']:.2f} % |")
        lines += ["", "| comparison (a vs b) | first opening a [s] | b [s] | losses a / b | back flank a / b |",
                  "|---|---|---|---|---|"]
        for row, c in report["comparison"].items():
            a, b = c["events"]["a"], c["events"]["b"]
            fo = lambda x: "none" if x is None else f"{x:.5f}"  # noqa: E731
            lines.append(f"| {row} | {fo(a['first_mesh_opening_s'])} | {fo(b['first_mesh_opening_s'])} | "
                         f"{a['mesh_contact_losses']} / {b['mesh_contact_losses']} | "
                         f"{a['back_flank_contacts']} / {b['back_flank_contacts']} |")
    if "mesh_variation" in report:
        mv = report["mesh_variation"]
        lines += ["", f"## (d) k_G varying over the tooth pitch (amplitude {mv['variation']:g})", "",
                  f"mesh frequency {mv['mesh_frequency_hz']:.1f} Hz, fault frequency {mv['fault_frequency_hz']:g} Hz, "
                  f"mean mesh force {mv['mean_force_N']:.4g} N", "",
                  "| line | f [Hz] | constant k_G [N] | k_G(theta) [N] |", "|---|---|---|---|"]
        for name in mv["lines"]["k_G(theta)"]:
            a, b = mv["lines"]["constant k_G"][name], mv["lines"]["k_G(theta)"][name]
            lines.append(f"| {name} | {b['f_hz']:.1f} | {a['amplitude_N']:.4g} | {b['amplitude_N']:.4g} |")
        st = mv.get("steady")
        if st:
            lines += ["", f"steady rolling (no fault): mesh frequency {st['mesh_frequency_hz']:.1f} Hz, mean force "
                      f"{st['mean_force_N']:.5g} N; least-squares line amplitudes "
                      + ", ".join(f"{k} {v:.4g} N" for k, v in st["amplitudes_N"].items())
                      + f"; first line / (a x mean force) = {st['first_line_over_variation_times_mean']:.3f}"]
    return lines


def write_figures(report: dict, runs: dict, series, fig_dir: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir.mkdir(parents=True, exist_ok=True)
    units = {"gear_mesh_force": "N", "silent_block_B_dynamic_force": "N", "ring_17_packet_dynamic_torsion": "rad",
             "bearing_B2_dynamic_radial_force": "N"}
    if "ffrf" in runs and "matrix_gyro" in runs:
        for name in PAPER_SIGNALS:
            fig, ax = plt.subplots(figsize=(8, 3.5))
            for key, style, label in (("matrix_paper_mass", ":", "matrix, the paper's block-diagonal M"),
                                      ("matrix_gyro", "-", "matrix (the data's model)"),
                                      ("matrix_reduced_corrected", "--", "matrix on the FFRF modes, rolling spins"),
                                      ("ffrf", "-", "FFRF (finite rotations)")):
                if key in runs:
                    r = runs[key]
                    ax.plot(r.t, signals_of(r)[name], style, lw=0.8, label=label)
            ax.set_xlabel("time [s]")
            ax.set_ylabel(f"{name} [{units[name]}]")
            ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(fig_dir / f"c_{name}.png", dpi=110)
            plt.close(fig)
    if series is not None:
        fig, axes = plt.subplots(len(PAPER_SIGNALS), 1, figsize=(8, 9), sharex=True)
        for ax, name in zip(axes, PAPER_SIGNALS):
            ax.plot(series["t"], series["reference"][name], "k-", lw=0.8, label="matrix, FFRF modes")
            ax.plot(series["t"], (4 * series["h2"][name] - series["h"][name]) / 3, "r--", lw=0.8,
                    label="FFRF, small fault x 1000 (Richardson)")
            ax.set_ylabel(f"{name} [{units[name]}]", fontsize=7)
        axes[0].legend(fontsize=7)
        axes[-1].set_xlabel("time [s]")
        fig.tight_layout()
        fig.savefig(fig_dir / "b_small_fault.png", dpi=110)
        plt.close(fig)
    if "ffrf_variation_steady" in runs:
        rec = runs["ffrf_variation_steady"].drive.hub.recorded()
        steady_line_figure(rec[:, 0], rec[:, 3], report["mesh_variation"]["steady"]["mesh_frequency_hz"],
                           fig_dir / "d_steady_gear_force.png")
    if "ffrf_variation" in runs and "ffrf" in runs:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for key, label in (("ffrf", "constant k_G"), ("ffrf_variation", "k_G(theta)")):
            f, A = spectrum(runs[key])
            ax.semilogy(f, np.maximum(A, 1e-3), lw=0.7, label=label)
        fm = report["mesh_variation"]["mesh_frequency_hz"]
        ax.axvline(fm, color="k", lw=0.5, ls=":")
        ax.set_xlim(0, 3 * fm)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("gear mesh force amplitude [N]")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(fig_dir / "d_gear_force_spectrum.png", dpi=110)
        plt.close(fig)


def steady_line_figure(t: np.ndarray, F: np.ndarray, f_m: float, path: Path) -> None:
    """(d) in steady rolling: the gear force over time and its spectrum with the mesh harmonics marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a0, a1) = plt.subplots(2, 1, figsize=(8, 6))
    a0.plot(1e3 * (t - t[0]), F, lw=0.7)
    a0.set_xlabel("time from t = 0 [ms]")
    a0.set_ylabel("gear mesh force [N]")
    w = np.hanning(F.size)
    A = 2.0 * np.abs(np.fft.rfft((F - F.mean()) * w)) / w.sum()
    f = np.fft.rfftfreq(F.size, float(np.median(np.diff(t))))
    a1.semilogy(f, np.maximum(A, 1e-2), lw=0.7, label="Hann window, whole record")
    for k in (1, 2, 3):
        a1.axvline(k * f_m, color="k", lw=0.5, ls=":")
    a1.set_xlim(0, 4 * f_m)
    a1.set_xlabel(f"frequency [Hz] (dotted: 1, 2, 3 x mesh frequency {f_m:.1f} Hz)")
    a1.set_ylabel("gear mesh force amplitude [N]")
    a1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
