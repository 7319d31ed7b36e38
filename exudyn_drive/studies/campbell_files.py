"""The files of the drive's Campbell diagram (`studies.campbell`): CSV tables, JSON, the figure.

`write_campbell` writes campbell_branches.csv (one row per speed and branch), campbell_lines.csv
(the excitation lines), campbell_crossings.csv and campbell.png. The figure: top left: damped
natural frequencies [Hz] over speed [km/h] up to the branches' range; top right: the same below
`ZOOM_HZ` (where rotor 1x, wheelset 1x and the fault torque lie); bottom: the damping ratios on a
log axis with the "lightly damped" threshold. Branch colour: the subsystem the
branch's label names first; line style: its whirl (forward solid, backward dashed, mixed dotted,
not a whirl thin). A step whose MAC is below `MAC_GAP` is left as a gap (the tracker's choice there
is not the same mode). Excitation lines in black, crossings marked: lightly damped filled red, the
others open grey.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..files import save_figure_atomic, write_atomic
from ..parameters.schema import DriveParameters
from .campbell import DriveCampbell, branch_rows, crossing_rows, line_rows, line_title, summary
from .mapplot import pyplot
from .store import write_csv

ZOOM_HZ = 100.0
MAC_GAP = 0.5
GROUP_COLOURS = {"rotor": "tab:blue", "drive-chain": "tab:purple", "gearbox wheel": "tab:pink",
                 "stator": "tab:green", "hollow shaft": "tab:orange", "wheelset": "tab:red"}
WHIRL_STYLE = {"forward": ("-", 1.6), "backward": ("--", 1.4), "mixed": (":", 1.6), "none": ("-", 0.8)}
LINE_STYLE = {"rotor_1x": "-", "wheelset_1x": (0, (6, 2)), "fault_torque": (0, (8, 2, 2, 2)),
              "gear_mesh": (0, (4, 1.5, 1, 1.5, 1, 1.5))}
LINE_WIDTH = 2.2


def group_of(label: str) -> str:
    """The subsystem a mode label names first ('hollow shaft bending z + ...' -> 'hollow shaft')."""
    for g in GROUP_COLOURS:
        if label.startswith(g):
            return g
    return "stator"


def _branches(ax, d: DriveCampbell, values: np.ndarray) -> None:
    v = d.speeds_kmh
    for b in range(d.n_branches):
        colour = GROUP_COLOURS[group_of(d.branch_label(b))]
        for k in range(1, len(v)):
            if d.mac[k, b] < MAC_GAP:
                continue
            ls, lw = WHIRL_STYLE.get(d.whirl[k][b], WHIRL_STYLE["none"])
            ax.plot(v[k - 1:k + 1], values[k - 1:k + 1, b], color=colour, ls=ls, lw=lw, solid_capstyle="butt")


def _lines(ax, d: DriveCampbell, params: DriveParameters, top: float) -> None:
    for name, f in d.lines_hz.items():
        ax.plot(d.speeds_kmh, np.where(f <= top * 1.05, f, np.nan), color="k", lw=LINE_WIDTH,
                ls=LINE_STYLE.get(name, "-"), label=line_title(name, params))


def _crossings(ax, d: DriveCampbell, top: float) -> None:
    for c in d.crossings:
        if c.frequency_hz <= top:
            if c.lightly_damped:
                ax.plot(c.speed_kmh, c.frequency_hz, "o", ms=5, mfc="red", mec="darkred", zorder=5)
            else:
                ax.plot(c.speed_kmh, c.frequency_hz, "o", ms=5, mfc="none", mec="0.4", zorder=5)


def plot_campbell(d: DriveCampbell, params: DriveParameters, path: Path, title: str) -> Path:
    plt = pyplot()
    from matplotlib.lines import Line2D

    fig = plt.figure(figsize=(15, 11.5))
    grid = fig.add_gridspec(2, 2, height_ratios=(2.2, 1.0), width_ratios=(1.25, 1.0))
    full, zoom, damping = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, :])
    f_top = float(np.nanmax(d.frequencies_hz)) * 1.03
    for ax, top in ((full, f_top), (zoom, ZOOM_HZ)):
        _branches(ax, d, d.frequencies_hz)
        _lines(ax, d, params, top)
        _crossings(ax, d, top)
        ax.set_ylim(0, top)
        ax.set_xlim(d.speeds_kmh[0], d.speeds_kmh[-1])
        ax.set_xlabel("speed v [km/h]")
        ax.set_ylabel("damped natural frequency Im(lambda) / 2 pi [Hz]")
        ax.grid(alpha=0.3)
    full.set_title(f"all {d.n_branches} branches")
    zoom.set_title(f"below {ZOOM_HZ:g} Hz")
    _branches(damping, d, d.damping_ratios)
    damping.axhline(d.zeta_max, color="0.5", lw=3, alpha=0.6)
    damping.text(d.speeds_kmh[0], d.zeta_max * 1.05, f" zeta_max = {d.zeta_max:g}: lightly damped below",
                 va="bottom", ha="left", fontsize=8, color="0.3")
    damping.set_yscale("log")
    damping.set_xlim(d.speeds_kmh[0], d.speeds_kmh[-1])
    damping.set_xlabel("speed v [km/h]")
    damping.set_ylabel("damping ratio zeta [-]")
    damping.grid(alpha=0.3, which="both")
    groups = sorted({group_of(d.branch_label(b)) for b in range(d.n_branches)}, key=list(GROUP_COLOURS).index)
    handles = [Line2D([], [], color=GROUP_COLOURS[g], lw=2, label=f"{g} mode") for g in groups]
    handles += [Line2D([], [], color="0.3", ls=WHIRL_STYLE[w][0], lw=WHIRL_STYLE[w][1],
                       label=f"whirl: {w}" if w != "none" else "not a whirl") for w in WHIRL_STYLE]
    handles += [Line2D([], [], color="k", lw=LINE_WIDTH, ls=LINE_STYLE.get(n, "-"), label=line_title(n, params))
                for n in d.lines_hz]
    handles += [Line2D([], [], ls="", marker="o", mfc="red", mec="darkred", label=f"crossing, zeta < {d.zeta_max:g}"),
                Line2D([], [], ls="", marker="o", mfc="none", mec="0.4", label="crossing, better damped"),
                Line2D([], [], color="0.5", lw=3, alpha=0.6, label="zeta_max")]
    fig.legend(handles=handles, loc="lower center", fontsize=9, ncol=6, framealpha=0.9, handlelength=4.5)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.075, 1, 1))
    save_figure_atomic(fig, path)
    plt.close(fig)
    return path


def write_campbell(d: DriveCampbell, params: DriveParameters, out: Path, title: str, figure: bool = True,
                   json_path: Path | None = None) -> list[Path]:
    """The CSV tables (and the figure, and the JSON summary when ``json_path`` is given); the paths written."""
    out = Path(out)
    paths = [write_csv(out / "campbell_branches.csv", branch_rows(d)),
             write_csv(out / "campbell_lines.csv", line_rows(d))]
    rows = crossing_rows(d)
    paths.append(write_csv(out / "campbell_crossings.csv", rows) if rows else
                 write_atomic(out / "campbell_crossings.csv", "line [-],branch [-],speed [km/h],frequency [Hz],"
                              "damping_ratio [-],lightly_damped [-],whirl [-],label [-]\n"))
    if figure:
        paths.append(plot_campbell(d, params, out / "campbell.png", title))
    if json_path is not None:
        paths.append(write_atomic(Path(json_path), json.dumps(summary(d), indent=1) + "\n"))
    return paths
