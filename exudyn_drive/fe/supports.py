"""Supports of a shaft to ground: diagonal point springs, bearings with named coefficients, fixed coordinates.

* :class:`PointSpring`: a spring and damper on each of a node's 6 coordinates, every value named
  (``ku, kv, kw, kphi, ktheta, kpsi`` in N/m or N m/rad, ``cu ... cpsi`` in N s/m or N m s/rad).
* :class:`Bearing`: the radial (v, w) stiffness and damping of a bearing, with the usual
  rotordynamic names ``k_vv, k_vw, k_wv, k_ww`` and ``c_vv ... c_ww``: the force on the shaft is
  ``-[[k_vv, k_vw], [k_wv, k_ww]] [v, w] - [[c_vv, c_vw], [c_wv, c_ww]] [v', w']``.  Each
  coefficient is a number or, with ``speeds`` (rad/s, strictly increasing), a table over speed,
  interpolated linearly and held constant beyond the table's ends.
* :func:`pinned`, :func:`clamped`: lists of (node, coordinate) for ``Shaft(..., fixed=...)``,
  which removes those coordinates from the equations (elimination, no penalty spring).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence, Union

import numpy as np

from ..errors import DriveInputError

DOF_NAMES: tuple[str, ...] = ("u", "v", "w", "phi", "theta", "psi")
_K_NAMES = ("ku", "kv", "kw", "kphi", "ktheta", "kpsi")
_C_NAMES = ("cu", "cv", "cw", "cphi", "ctheta", "cpsi")
BEARING_K = ("k_vv", "k_vw", "k_wv", "k_ww")
BEARING_C = ("c_vv", "c_vw", "c_wv", "c_ww")
_DIRECT = ("k_vv", "k_ww", "c_vv", "c_ww")  # must be >= 0

Coefficient = Union[float, Sequence[float]]


def _node(owner: str, node: object) -> None:
    if isinstance(node, bool) or not isinstance(node, (int, np.integer)) or node < 0:
        raise DriveInputError(f"{owner}: node must be a non-negative integer, got {node!r}")


@dataclass(frozen=True)
class PointSpring:
    """Diagonal spring and damper to ground on the coordinates of ``node``; every value named.

    ``PointSpring(0, kv=1e6, kw=1e6)``; values not given are 0.  Stiffness and damping must be
    finite and >= 0.  ``stiffness`` and ``damping`` give the six values in DOF_NAMES order.
    """

    node: int
    ku: float = field(default=0.0, kw_only=True)
    kv: float = field(default=0.0, kw_only=True)
    kw: float = field(default=0.0, kw_only=True)
    kphi: float = field(default=0.0, kw_only=True)
    ktheta: float = field(default=0.0, kw_only=True)
    kpsi: float = field(default=0.0, kw_only=True)
    cu: float = field(default=0.0, kw_only=True)
    cv: float = field(default=0.0, kw_only=True)
    cw: float = field(default=0.0, kw_only=True)
    cphi: float = field(default=0.0, kw_only=True)
    ctheta: float = field(default=0.0, kw_only=True)
    cpsi: float = field(default=0.0, kw_only=True)

    def __post_init__(self) -> None:
        _node("PointSpring", self.node)
        for name in _K_NAMES + _C_NAMES:
            value = getattr(self, name)
            try:
                ok = math.isfinite(float(value)) and float(value) >= 0.0
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise DriveInputError(f"PointSpring at node {self.node}: {name} = {value!r}, "
                                      "expected a finite value >= 0")
            object.__setattr__(self, name, float(value))

    @property
    def stiffness(self) -> tuple[float, ...]:
        return tuple(getattr(self, n) for n in _K_NAMES)

    @property
    def damping(self) -> tuple[float, ...]:
        return tuple(getattr(self, n) for n in _C_NAMES)


@dataclass(frozen=True)
class Bearing:
    """Radial bearing to ground at ``node``: stiffness k_ij (N/m) and damping c_ij (N s/m), i, j in v, w.

    Coefficients are numbers, or sequences of ``len(speeds)`` values at the spin speeds
    ``speeds`` (rad/s, finite, >= 0, strictly increasing).  k_vv, k_ww, c_vv, c_ww must be >= 0;
    the cross-coupled k_vw, k_wv, c_vw, c_wv may have either sign.
    """

    node: int
    k_vv: Coefficient = field(default=0.0, kw_only=True)
    k_vw: Coefficient = field(default=0.0, kw_only=True)
    k_wv: Coefficient = field(default=0.0, kw_only=True)
    k_ww: Coefficient = field(default=0.0, kw_only=True)
    c_vv: Coefficient = field(default=0.0, kw_only=True)
    c_vw: Coefficient = field(default=0.0, kw_only=True)
    c_wv: Coefficient = field(default=0.0, kw_only=True)
    c_ww: Coefficient = field(default=0.0, kw_only=True)
    speeds: Sequence[float] | None = field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        _node("Bearing", self.node)
        where = f"Bearing at node {self.node}"
        table = None
        if self.speeds is not None:
            table = _float_array(where, "speeds", self.speeds)
            if table.ndim != 1 or table.size < 2:
                raise DriveInputError(f"{where}: speeds must hold at least 2 values, got {self.speeds!r}")
            if np.any(table < 0.0):
                raise DriveInputError(f"{where}: speeds = {table.tolist()} rad/s, expected values >= 0")
            if np.any(np.diff(table) <= 0.0):
                k = int(np.flatnonzero(np.diff(table) <= 0.0)[0])
                raise DriveInputError(f"{where}: speeds must be strictly increasing, got speeds[{k + 1}] = "
                                      f"{table[k + 1]:g} after {table[k]:g} rad/s")
            object.__setattr__(self, "speeds", tuple(table.tolist()))
        for name in BEARING_K + BEARING_C:
            values = _float_array(where, name, getattr(self, name))
            if values.ndim == 0:
                stored: float | tuple[float, ...] = float(values)
            elif table is None:
                raise DriveInputError(f"{where}: {name} is a table of {values.size} values but no speeds are given")
            elif values.shape != table.shape:
                raise DriveInputError(f"{where}: {name} has {values.size} values, expected {table.size} "
                                      "(one per entry of speeds)")
            else:
                stored = tuple(values.tolist())
            if name in _DIRECT and np.any(values < 0.0):
                raise DriveInputError(f"{where}: {name} = {values.tolist()}, expected values >= 0")
            object.__setattr__(self, name, stored)

    def _at(self, name: str, speed: float) -> float:
        value = getattr(self, name)
        if isinstance(value, tuple):
            return float(np.interp(speed, self.speeds, value))
        return value

    def coefficients(self, speed: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(2, 2) stiffness and damping on (v, w) at spin speed ``speed`` (rad/s)."""
        if not (math.isfinite(speed) and speed >= 0.0):
            raise DriveInputError(f"speed = {speed!r} rad/s, expected a finite value >= 0")
        k = np.array([[self._at(n, speed) for n in BEARING_K[:2]], [self._at(n, speed) for n in BEARING_K[2:]]])
        c = np.array([[self._at(n, speed) for n in BEARING_C[:2]], [self._at(n, speed) for n in BEARING_C[2:]]])
        return k, c


def _float_array(where: str, name: str, value: object) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DriveInputError(f"{where}: {name} = {value!r}, expected a number or a list of numbers") from None
    if arr.ndim > 1 or not np.all(np.isfinite(arr)):
        raise DriveInputError(f"{where}: {name} = {value!r}, expected finite numbers")
    return arr


def pinned(node: int) -> tuple[tuple[int, str], ...]:
    """The lateral displacements v, w of ``node`` fixed (a rigid, frictionless radial support)."""
    return ((node, "v"), (node, "w"))


def clamped(node: int) -> tuple[tuple[int, str], ...]:
    """All six coordinates of ``node`` fixed."""
    return tuple((node, name) for name in DOF_NAMES)
