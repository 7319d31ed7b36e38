"""Units accepted in parameter files and their conversion to SI.

A parameter declares its SI unit; a file may give the value in any unit of the same
dimension listed here (``mm`` for a length, ``km/h`` for a speed, ``deg`` for an angle).
"""
from __future__ import annotations

import math

# unit -> (dimension, factor to the SI unit of that dimension)
UNITS: dict[str, tuple[str, float]] = {
    "-": ("dimensionless", 1.0),
    "m": ("length", 1.0),
    "mm": ("length", 1e-3),
    "m/s": ("speed", 1.0),
    "km/h": ("speed", 1.0 / 3.6),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "s/m": ("inverse speed", 1.0),
    "1/s": ("rate", 1.0),
    "Hz": ("frequency", 1.0),
    "rad": ("angle", 1.0),
    "deg": ("angle", math.pi / 180.0),
    "kg": ("mass", 1.0),
    "t": ("mass", 1e3),
    "kg m^2": ("inertia", 1.0),
    "kg/m^3": ("density", 1.0),
    "N": ("force", 1.0),
    "kN": ("force", 1e3),
    "N m": ("torque", 1.0),
    "kN m": ("torque", 1e3),
    "N m^2": ("force area", 1.0),
    "Pa": ("pressure", 1.0),
    "MPa": ("pressure", 1e6),
    "GPa": ("pressure", 1e9),
    "N/m": ("stiffness", 1.0),
    "kN/mm": ("stiffness", 1e6),
    "MN/m": ("stiffness", 1e6),
    "N m/rad": ("rotational stiffness", 1.0),
    "kN m/rad": ("rotational stiffness", 1e3),
    "MN m/rad": ("rotational stiffness", 1e6),
    "N s/m": ("damping", 1.0),
    "N s": ("force time", 1.0),
    "N m s": ("torque time", 1.0),
}


def to_si(value: float, unit: str, si_unit: str) -> float:
    """Convert ``value`` given in ``unit`` to ``si_unit``; ValueError if not the same dimension."""
    if unit not in UNITS:
        raise ValueError(f"unknown unit {unit!r}; known: {', '.join(sorted(UNITS))}")
    dim, factor = UNITS[unit]
    si_dim, si_factor = UNITS[si_unit]
    if dim != si_dim:
        raise ValueError(f"unit {unit!r} is {_a(dim)}, expected {_a(si_dim)} such as {si_unit!r}")
    return value * factor / si_factor


def _a(noun: str) -> str:
    """The noun with its indefinite article ('an angle', 'a length')."""
    return f"{'an' if noun[:1].lower() in 'aeiou' else 'a'} {noun}"
