"""Figures beyond one run's time histories: Fig. 5 (adhesion), Fig. 7 (torque), spectra, mode shapes, series."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .analysis.modes import undamped_modes  # noqa: E402
from .drive import dofs  # noqa: E402
from .drive.creep import adhesion_law  # noqa: E402
from .drive.model import DriveModel  # noqa: E402
from .plots import shade_mesh_open  # noqa: E402
from .files import save_figure_atomic  # noqa: E402
from .results import RunResult  # noqa: E402

SPEEDS_KMH = (40, 80, 120, 160, 200)  # paper, Fig. 5


def _finish(fig, path: Path) -> Path:
    fig.tight_layout()
    out = save_figure_atomic(fig, Path(path))
    plt.close(fig)
    return out


def adhesion_figure(model: DriveModel, path: Path, speeds_kmh: Sequence[float] = SPEEDS_KMH) -> Path:
    """Fig. 5: mu(s, v) for the five speeds, the maxima and the operating point marked."""
    law = adhesion_law(model.params)
    s = np.linspace(1e-5, 0.1, 800)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for v in speeds_kmh:
        line, = ax.plot(s, law.mu(s, v / 3.6), lw=1.2, label=f"v = {v:g} km/h")
        s_max, mu_max = law.maximum(v / 3.6)
        ax.plot(s_max, mu_max, "v", color=line.get_color(), ms=6)
    ax.plot(model.s0, law.mu(model.s0, model.speed), "ko", ms=7,
            label=f"operating point s0 = {model.s0:g}, {model.speed * 3.6:g} km/h")
    ax.set(xlabel="longitudinal creepage s [-]", ylabel="adhesion coefficient mu(s, v) [-]",
           title=f"Fig. 5: creep characteristics, Polach {model.params.adhesion.condition} "
                 f"({model.params.meta.name} data; triangles: maxima)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def torque_figure(model: DriveModel, path: Path, t_end: float = 0.2) -> Path:
    """Fig. 7: the motor torque before and during the short circuit, eq. (33)-(34)."""
    t = np.linspace(-0.02, t_end, 4000)
    fig, ax = plt.subplots(figsize=(7.5, 4))
    ax.plot(t, model.torque(t) / 1e3, lw=1.0, label="M(t)")
    env = model.torque.M0 * np.exp(-model.torque.decay * np.clip(t, 0, None)) / 1e3
    ax.plot(t[t >= 0], env[t >= 0], "k--", lw=0.7, label="+- M0 exp(-D Omega t)")
    ax.plot(t[t >= 0], -env[t >= 0], "k--", lw=0.7)
    ax.axhline(model.torque.M_steady / 1e3, color="tab:green", lw=0.8, ls=":", label="steady M(s0, v)")
    tq = model.torque
    ax.set(xlabel="time t [s]", ylabel="motor torque M [kN m]",
           title=f"Fig. 7: short-circuit torque, eq. (33)-(34)\nf = {tq.Omega / 2 / np.pi:g} Hz, "
                 f"M0 = {tq.M0 / 1e3:.1f} kN m, D Omega = {tq.decay:g} 1/s, phase Omega dt = {tq.phase:.3f} rad")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def spectrum_figure(run: RunResult, path: Path, signal: str = "gear_mesh_force", n_modes: int = 12) -> Path:
    """Time history and amplitude spectrum of a signal, with 90 Hz and the damped eigenfrequencies marked."""
    s = run.signal(signal)
    x = s.values - s.values.mean()
    dt = run.t[1] - run.t[0]
    w = np.hanning(x.size)
    X = np.abs(np.fft.rfft(x * w)) * 2 / w.sum()
    f = np.fft.rfftfreq(x.size, dt)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6.5))
    a1.plot(run.t, s.values, lw=0.8)
    shade_mesh_open(a1, run)
    a1.set(xlabel="time t [s]", ylabel=f"{s.name} [{s.unit}]", title=f"{s.name}: time history and spectrum "
                                                                      f"({run.engine}, {run.mesh} mesh)")
    a1.grid(alpha=0.3)
    a2.semilogy(f, np.maximum(X, 1e-12 * X.max()), lw=0.8, label="amplitude spectrum (Hann window)")
    fmax = min(f[-1], 600.0)
    a2.axvline(run.model.torque.Omega / (2 * np.pi), color="tab:red", lw=1.0, label="torque frequency")
    carriers = mesh_modes(run.model, fmax, n_modes)
    top = max((sh for _, sh in carriers), default=1.0)
    for k, (f_k, share) in enumerate(carriers):
        a2.axvline(f_k, color="k", lw=0.5 + 2.5 * share / top, ls=":", alpha=0.8,
                   label="eigenfrequencies that carry the mesh (line width: share)" if k == 0 else None)
        a2.text(f_k, 1.02, f"{f_k:.0f}", transform=a2.get_xaxis_transform(), fontsize=6, ha="center")
    a2.set(xlim=(0, fmax), xlabel="frequency f [Hz]", ylabel=f"amplitude [{s.unit}]")
    a2.grid(alpha=0.3, which="both")
    a2.legend(fontsize=8)
    return _finish(fig, path)


def mesh_modes(model: DriveModel, fmax: float, n: int) -> list[tuple[float, float]]:
    """(frequency [Hz], share) of the undamped modes below fmax that carry most of the mesh.

    Share: the mode's part of the static mesh compliance, (c_G . v_k)^2 / omega_k^2 over the sum,
    i.e. how much of a quasi-static mesh load it takes up.
    """
    und = undamped_modes(model)
    f = und.frequencies_hz
    c = und.shapes.T @ model.mesh.c_G
    w = np.where(f > 1e-3, (c / np.maximum(2 * np.pi * f, 1e-9)) ** 2, 0.0)
    share = w / w.sum()
    idx = [i for i in np.argsort(-share) if 0.5 < f[i] < fmax][:n]
    return [(float(f[i]), float(share[i])) for i in sorted(idx, key=lambda i: f[i])]


def _body_lines(model: DriveModel):
    """Node groups drawn as lines: rotor shaft, hollow shaft, axle; rings and stator as points."""
    return {"rotor": list(dofs.ROTOR_SHAFT_NODES), "hollow shaft": list(dofs.HOLLOW_NODES),
            "wheelset": list(dofs.WHEELSET_NODES)}


def mode_shape_figure(model: DriveModel, path: Path, n_modes: int = 6) -> Path:
    """The lowest oscillatory undamped modes on a line drawing of the drive (side and top view).

    Each node is drawn at its position in the stator frame moved by the scaled modal
    translation; the torsion of the shafts is drawn as the tangential motion of a point at
    a radius of 0.2 m above the axis, so that torsion modes show too.
    """
    und = undamped_modes(model)
    geom = model.geometry
    idx = [i for i in range(len(und.frequencies_hz)) if i >= und.n_rigid][:n_modes]
    fig, axes = plt.subplots(len(idx), 2, figsize=(11, 2.3 * len(idx)), squeeze=False)
    box = np.array([[-0.6, -0.35, -0.35], [0.6, -0.35, -0.35], [0.6, 0.35, 0.35], [-0.6, 0.35, 0.35],
                    [-0.6, -0.35, -0.35]])
    for row, i in enumerate(idx):
        v = und.shapes[:, i]
        moves = {n: geom.node_motion(n) @ v for n in range(1, 33) if n in geom.positions}
        amp = max(np.abs(m[:3]).max() + 0.2 * np.abs(m[3:]).max() for m in moves.values())
        scale = 0.12 / amp if amp > 0 else 0.0
        for col, (ax_i, ax_name) in enumerate(((1, "y (up)"), (2, "z (forward)"))):
            ax = axes[row, col]
            for name, nodes in _body_lines(model).items():
                x0 = np.array([geom.positions[n] for n in nodes])
                d = np.array([moves[n][:3] + np.cross(moves[n][3:], [0.0, 0.2, 0.0]) * (col == 1) for n in nodes])
                ax.plot(x0[:, 0], x0[:, ax_i], color="0.8", lw=1)
                ax.plot(x0[:, 0] + scale * d[:, 0], x0[:, ax_i] + scale * d[:, ax_i], lw=1.6, label=name)
            st = moves[20]
            b = box + scale * (st[:3] + np.cross(st[3:], box))
            ax.plot(box[:, 0], box[:, ax_i], color="0.8", lw=0.8)
            ax.plot(b[:, 0], b[:, ax_i], "k-", lw=1.0, label="stator")
            ax.set(ylabel=f"{ax_name} [m]", aspect="equal")
            ax.set_title(f"mode {row + 1}: {und.frequencies_hz[i]:.2f} Hz, {und.labels[i]}"
                         + (" (side view)" if col == 0 else " (top view; torsion as motion at 0.2 m)"), fontsize=8)
            ax.grid(alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("x along the axle [m]")
        axes[-1, 1].set_xlabel("x along the axle [m]")
    fig.suptitle(f"Lowest undamped modes of eq. (37), {model.params.meta.name} data (grey: at rest)")
    return _finish(fig, path)


def series_figure(runs: Sequence[RunResult], labels: Sequence[str], signal: str, title: str, path: Path) -> Path:
    """One signal of several runs overlaid."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    styles = ("-", "--", ":", "-.")
    for k, (r, lab) in enumerate(zip(runs, labels)):
        s = r.signal(signal)
        ax.plot(r.t, s.values, lw=0.9, ls=styles[k % 4] if len(runs) <= 4 else "-", label=lab)
    if len({r.model for r in runs}) == 1:  # one drive: shade where its (first) backlash run has the mesh open
        shade_mesh_open(ax, next((r for r in runs if r.mesh == "backlash"), runs[0]))
    s = runs[0].signal(signal)
    ax.set(xlabel="time t [s]", ylabel=f"{s.name} [{s.unit}]", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def peaks_figure(x: Sequence[float], rows: dict[str, Sequence[float]], xlabel: str, title: str, path: Path) -> Path:
    """Peaks of several signals against a scanned quantity, each normalized by its largest value."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for name, vals in rows.items():
        vals = np.asarray(vals, float)
        top = np.abs(vals).max()
        # a signal that is zero at every point (e.g. no clutch torque in the data) is drawn at zero, not as 0/0
        ax.plot(x, vals / top if top > 0 else vals, "o-", label=f"{name} (max {top:.3g})")
    ax.set(xlabel=xlabel, ylabel="peak / largest peak [-]", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _finish(fig, path)
