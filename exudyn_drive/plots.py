"""Figures of a run: the paper's Fig. 9-12 quantities and the excitation, PNG by default."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .drive.gear import CONTACT  # noqa: E402
from .errors import DriveInputError  # noqa: E402
from .files import save_figure_atomic  # noqa: E402

if TYPE_CHECKING:
    from .results import RunResult

PAPER_FIGURES = {
    "fig09_gear_mesh_force": ("gear_mesh_force", "Fig. 9: force transmitted by the gear mesh"),
    "fig10_silent_block_B_force": ("silent_block_B_dynamic_force", "Fig. 10: dynamic force transmitted by silent block B"),
    "fig11_ring_17_packet_torsion": ("ring_17_packet_dynamic_torsion",
                                     "Fig. 11: dynamic torsion of the ring 17 / packet coupling"),
    "fig12_bearing_B2_radial_force": ("bearing_B2_dynamic_radial_force", "Fig. 12: dynamic radial force of bearing B2"),
}
EXTRA_FIGURES = {
    "motor_torque": ("motor_torque", "Motor air-gap torque M(t), eq. (33)-(34)"),
    "mesh_deformation": ("mesh_deformation", "Mesh deformation delta = c_G^T q"),
    "creepage": ("creepage_28", "Longitudinal creepage of the wheels, eq. (19)"),
}


def _label(r: "RunResult", with_point: bool = False) -> str:
    m = f" m={r.modes}" if r.modes else ""
    point = f", s0 = {r.model.s0:g}, v = {r.model.speed * 3.6:g} km/h" if with_point else ""
    return f"{r.engine}/{r.solver}{m}, {r.mesh} mesh{point}"


def _points_differ(runs: list["RunResult"]) -> bool:
    """Whether the runs are at different operating points (then each label says its own)."""
    return len({(r.model.s0, r.model.speed, r.model.params.operating_point.N0) for r in runs}) > 1


def shade_mesh_open(ax, r: "RunResult") -> None:
    """Shade the intervals where the mesh is open (gap or back flank)."""
    if r.mesh != "backlash":
        return
    reg = r.signal("mesh_regime").values
    open_ = reg != CONTACT
    if not open_.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate([[0], open_.astype(int), [0]])))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(r.t[a], r.t[min(b, len(r.t) - 1)], color="tab:red", alpha=0.12, lw=0,
                   label="mesh open" if k == 0 else None)


def time_figure(runs: list["RunResult"], signal: str, title: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 4))
    differ = _points_differ(runs)
    for r in runs:
        s = r.signal(signal)
        ax.plot(r.t, s.values, lw=0.9, label=_label(r, differ))
    shade_mesh_open(ax, next((r for r in runs if r.mesh == "backlash"), runs[0]))
    s = runs[0].signal(signal)
    m = runs[0].model
    point = ("operating points in the legend" if differ else
             f"s0 = {m.s0:g}, v = {m.speed * 3.6:g} km/h, N0 = {m.params.operating_point.N0:g} N")
    ax.set(xlabel="time t [s]", ylabel=f"{s.name} [{s.unit}]", title=f"{title}\n{point} ({m.params.meta.name} data)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    out = save_figure_atomic(fig, path)
    plt.close(fig)
    return out


def paper_figures(r: "RunResult", fig_dir: Path, compare: "RunResult | None" = None) -> list[Path]:
    if compare is not None and not all(hasattr(compare, a) for a in ("signal", "t", "model", "mesh")):
        raise DriveInputError(f"compare = {type(compare).__name__}: expected a RunResult (or None)")
    runs = [r] if compare is None else [r, compare]
    paths = []
    for stem, (sig, title) in {**PAPER_FIGURES, **EXTRA_FIGURES}.items():
        if stem == "creepage":
            paths.append(_creepage_figure(runs, fig_dir / f"{stem}.png"))
            continue
        paths.append(time_figure(runs, sig, title, fig_dir / f"{stem}.png"))
    return paths


def _creepage_figure(runs: list["RunResult"], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 4))
    differ = _points_differ(runs)
    for r in runs:
        for node in (28, 30):
            ax.plot(r.t, r.signal(f"creepage_{node}").values, lw=0.9, label=f"wheel {node}, {_label(r, differ)}")
    ax.axhline(runs[0].model.s0, color="k", lw=0.6, ls="--", label="s0")
    ax.set(xlabel="time t [s]", ylabel="creepage s [-]", title=EXTRA_FIGURES["creepage"][1])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = save_figure_atomic(fig, path)
    plt.close(fig)
    return out
