"""The interval test of the exact propagator: may delta leave its mesh regime inside a step?

A step is marked when delta changes regime at its end, or when the cubic Hermite interpolant of
delta from the values and rates at both ends leaves the regime at one of seven inner points.
"""
from __future__ import annotations

import numpy as np

from ..drive.gear import BACK_FLANK, CONTACT, GAP

HERMITE_SAMPLES = np.linspace(0.0, 1.0, 9)[1:-1]
HERMITE_SAMPLES_PY = tuple(float(x) for x in HERMITE_SAMPLES)
HERMITE_BASIS = np.array([[2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2]
                          for s in HERMITE_SAMPLES])


def regime_scalar(d: float, u: float) -> int:
    """`gear.mesh_regime` of one float: the same comparisons, without the per-call array machinery."""
    return CONTACT if d >= 0.0 else (GAP if d >= -u else BACK_FLANK)


def outside(r: int, values: np.ndarray, u: float) -> np.ndarray:
    """True where a value of delta is not in regime r (contact >= 0 > gap >= -u > back flank; NaN: outside).

    The comparisons of `gear.mesh_regime` (regime != r, or NaN), two of them at most per value."""
    if r == CONTACT:
        return ~(values >= 0.0)
    if r == GAP:
        return (values >= 0.0) | ~(values >= -u)
    if r == BACK_FLANK:
        return (values >= 0.0) | (values >= -u) | np.isnan(values)
    return np.ones(np.shape(values), dtype=bool)


def marked(r: int, d: np.ndarray, v: np.ndarray, u: float) -> np.ndarray:
    """Per interval between the points of d: regime change at its end or Hermite interpolant leaving r.

    d: delta at m + 1 points, v: its rate times the interval length there.
    """
    m = d.size - 1
    ends = np.empty((4, m))
    ends[0], ends[1], ends[2], ends[3] = d[:-1], v[:-1], d[1:], v[1:]
    values = np.empty((8, m))
    values[0] = d[1:]
    np.matmul(HERMITE_BASIS, ends, out=values[1:])
    return outside(r, values, u).any(axis=0)
