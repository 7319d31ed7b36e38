"""Heat maps over speed x creepage, shared by the stability map and the load map.

Rows are the CSV rows of a map (``speed [km/h]``, ``s0 [-]``, ...); `grid_of` puts one column
on the (speed, s0) grid, `heatmap` draws it over a logarithmic creepage axis with the adhesion
maximum s_max(v) of `adhesion_maximum_curve` as a dashed line.
"""
from __future__ import annotations

import numpy as np


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _edges(x: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around the grid points: midpoints (geometric on a log axis), the ends mirrored."""
    x = np.asarray(x, dtype=float)
    if x.size == 1:
        return np.array([x[0] / 1.2, x[0] * 1.2]) if log else np.array([x[0] - 10, x[0] + 10])
    y = np.log(x) if log else x
    mid = 0.5 * (y[1:] + y[:-1])
    e = np.concatenate([[y[0] - (mid[0] - y[0])], mid, [y[-1] + (y[-1] - mid[-1])]])
    return np.exp(e) if log else e


def grid_of(rows: list[dict], key: str, **fixed) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """speeds (ascending), s0 (ascending), Z[speed, s0] of ``key`` (NaN where absent)."""
    rs = [r for r in rows if all(r.get(k) == v for k, v in fixed.items())]
    v = np.array(sorted({r["speed [km/h]"] for r in rs}))
    s = np.array(sorted({r["s0 [-]"] for r in rs}))
    Z = np.full((v.size, s.size), np.nan)
    iv = {x: i for i, x in enumerate(v)}
    js = {x: j for j, x in enumerate(s)}
    for r in rs:
        val = r.get(key)
        Z[iv[r["speed [km/h]"]], js[r["s0 [-]"]]] = np.nan if val is None or isinstance(val, str) else val
    return v, s, Z


def adhesion_maximum_curve(params, speeds_kmh: np.ndarray, n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """(speed [km/h], s_max(v)) on a fine speed grid covering the map."""
    from ..drive.creep import adhesion_law

    law = adhesion_law(params)
    lo, hi = float(np.min(speeds_kmh)), float(np.max(speeds_kmh))
    pad = 0.5 * (hi - lo) / max(1, len(speeds_kmh) - 1) if hi > lo else 10.0
    vv = np.linspace(max(1.0, lo - pad), hi + pad, n)
    return vv, np.array([law.maximum(x / 3.6)[0] for x in vv])


def heatmap(ax, v: np.ndarray, s: np.ndarray, Z: np.ndarray, cbar_label: str, curve=None, **kw):
    """Z over s0 (log x) and speed (y); the adhesion maximum s_max(v) as a dashed line."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    mesh = ax.pcolormesh(_edges(s, True), _edges(v, False), Z, shading="flat", **kw)
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set(xlabel="creepage before the fault s0 [-]", ylabel="speed v [km/h]")
    if curve is not None:
        ax.plot(curve[1], curve[0], "w--", lw=1.6)
        ax.plot(curve[1], curve[0], "k--", lw=0.8, label="adhesion maximum s_max(v)")
    ax.set_xlim(_edges(s, True)[[0, -1]])
    ax.set_ylim(_edges(v, False)[[0, -1]])
    cb = ax.figure.colorbar(mesh, ax=ax)
    cb.set_label(cbar_label)
    return mesh
