"""Consistency checks across parameters: the layout of the gear pair and the shafts."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .schema import Adhesion, DriveParameters

TOL_LENGTH = 1e-4  # m: layout numbers are given to 0.01 mm
TOL_ANGLE = math.radians(0.05)


def s0_outside(ad: Adhesion, s0: float) -> str | None:
    """Why a creepage s0 lies outside the adhesion characteristic's range (the end of a message), or None."""
    if math.isfinite(s0) and 0.0 < s0 <= ad.creepage_max:
        return None
    return f"outside the adhesion characteristic, expected 0 < s0 <= {ad.creepage_max:g} (adhesion.creepage_max)"


def speed_outside(ad: Adhesion, speed: float) -> str | None:
    """Why a speed [m/s] lies outside the adhesion characteristic's range (the end of a message), or None."""
    if math.isfinite(speed) and ad.speed_min <= speed <= ad.speed_max:
        return None
    return (f"outside the adhesion characteristic, expected {ad.speed_min * 3.6:g} to {ad.speed_max * 3.6:g} km/h "
            "(adhesion.speed_min, speed_max)")


def check_consistency(p: DriveParameters) -> list[str]:
    """One line per inconsistency, each naming the keys and what was expected."""
    err: list[str] = []
    lay, g, rot = p.layout, p.gear, p.rotor
    p19 = np.array(lay.point_19)
    dy, dz = lay.rotor_axis_y - p19[1], lay.rotor_axis_z - p19[2]
    centre_distance = math.hypot(dy, dz)
    if abs(centre_distance - (g.r_P + g.r_G)) > TOL_LENGTH:
        err.append(f"key 'layout.point_19' = {list(lay.point_19)}: centre distance to the rotor axis is "
                   f"{centre_distance:.5f} m, expected r_P + r_G = {g.r_P + g.r_G:.5f} m")
    gamma = math.atan2(dy, dz)
    if abs(gamma - g.gamma) > TOL_ANGLE:
        err.append(f"key 'gear.gamma' = {math.degrees(g.gamma):.3f} deg: the layout puts the centre line at "
                   f"{math.degrees(gamma):.3f} deg from z (expected them equal)")
    if (g.z_P > 0) != (g.z_G > 0):
        err.append(f"key 'gear.z_P' = {g.z_P:g}, 'gear.z_G' = {g.z_G:g}: expected both tooth numbers or neither (0)")
    elif g.z_P > 0:
        for key, z in (("gear.z_P", g.z_P), ("gear.z_G", g.z_G)):
            if z != int(z) or z < 5:
                err.append(f"key {key!r} = {z:g}: expected a whole number of teeth >= 5")
        if abs((g.z_G / g.z_P) / (g.r_G / g.r_P) - 1) > 1e-3:
            err.append(f"key 'gear.z_G' / 'gear.z_P' = {g.z_G:g} / {g.z_P:g} = {g.z_G / g.z_P:.5f}: contradicts "
                       f"r_G / r_P = {g.r_G / g.r_P:.5f} by more than 0.1 %")
    if not 0 <= g.k_G_variation < 0.5:
        err.append(f"key 'gear.k_G_variation' = {g.k_G_variation:g}: expected an amplitude in [0, 0.5)")
    x16 = lay.rotor_x_origin - rot.node_x[-1]
    if abs(x16 - p19[0]) > TOL_LENGTH:
        err.append(f"key 'layout.point_19' x = {p19[0]} m: the pinion (rotor node 16) is at x_S = {x16:.4g} m, "
                   f"expected the gear plane at the pinion")
    if abs(p.hollow_shaft.node_x[0] - p19[0]) > TOL_LENGTH:
        err.append(f"key 'hollow_shaft.node_x' first = {p.hollow_shaft.node_x[0]} m: expected node 21 in the "
                   f"gear plane x = {p19[0]} m (disc clutch)")
    for key, xs in (("rotor.node_x", rot.node_x), ("hollow_shaft.node_x", p.hollow_shaft.node_x),
                    ("wheelset.node_x", p.wheelset.node_x)):
        if any(b <= a for a, b in zip(xs, xs[1:])):
            err.append(f"key {key!r} = {list(xs)}: expected strictly increasing node positions")
    for key, d_in, d_out in [("rotor.element_inner_diameter", i, o)
                             for i, o in zip(rot.element_inner_diameter, rot.element_outer_diameter)] + \
            [("hollow_shaft.inner_diameter", p.hollow_shaft.inner_diameter, p.hollow_shaft.outer_diameter)]:
        if d_in >= d_out:
            err.append(f"key {key!r} = {d_in} m: expected less than the outer diameter {d_out} m")
            break
    for key, x in (("rotor.ring_17_x", rot.ring_17_x), ("rotor.ring_18_x", rot.ring_18_x)):
        if not rot.node_x[0] <= x <= rot.node_x[-1]:
            err.append(f"key {key!r} = {x} m: expected a position on the rotor shaft "
                       f"[{rot.node_x[0]}, {rot.node_x[-1]}] m")
    ws = p.wheelset.node_x
    hs = p.hollow_shaft.node_x
    if not ws[0] <= hs[-1] <= ws[-1]:
        err.append(f"key 'hollow_shaft.node_x' last = {hs[-1]} m: expected the claw clutch (node 25) within the "
                   f"axle [{ws[0]}, {ws[-1]}] m")
    ad, op = p.adhesion, p.operating_point
    if ad.speed_min >= ad.speed_max:
        err.append(f"key 'adhesion.speed_min' = {ad.speed_min * 3.6:g} km/h: expected below adhesion.speed_max = "
                   f"{ad.speed_max * 3.6:g} km/h")
    elif speed_outside(ad, op.speed):
        err.append(f"key 'operating_point.speed' = {op.speed * 3.6:g} km/h: {speed_outside(ad, op.speed)}")
    if s0_outside(ad, op.s0):
        err.append(f"key 'operating_point.s0' = {op.s0:g}: {s0_outside(ad, op.s0)}")
    return err


PLAUSIBLE_FACTOR = 1e6  # (messages: "1e+06") a positive parameter more than this factor from the default data's is refused
_MAGNITUDE_CHECKS = ("positive", "nonnegative", "list_positive", "list_nonnegative", "vec3_positive")
_SIGNED_CHECKS = ("any", "vec3", "list")  # coordinates [m]: any sign, zero allowed; bounded by the drive's size


def _leaves(obj, ref, prefix: str = ""):
    """(key, field, value, reference value) of every parameter below ``obj``, ``ref`` its counterpart."""
    for f in dataclasses.fields(obj):
        value, base = getattr(obj, f.name), getattr(ref, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, base, f"{name}.")
        else:
            yield name, f, value, base


def _numbers(x) -> tuple:
    return x if isinstance(x, tuple) else (x,)


def check_plausibility(p: DriveParameters, reference: DriveParameters) -> list[str]:
    """One line per parameter far outside ``reference`` (the default data), by `PLAUSIBLE_FACTOR`.

    Values that pass the checks of their own (positive, finite) but are 1e6 times the default
    data's, or smaller than its millionth, make the model meaningless (a mass ratio of 1e300)
    and overflow the engines; they are refused by key. Zero (where allowed) is not checked.
    A coordinate (any sign, zero allowed) more than `PLAUSIBLE_FACTOR` times the largest coordinate
    of the default data (the drive's size) from the origin is refused the same way.
    """
    err: list[str] = []
    size = max((abs(v) for _, f, value, _ in _leaves(reference, reference)
                if f.metadata.get("check") in _SIGNED_CHECKS for v in _numbers(value)), default=0.0)
    for name, f, value, base in _leaves(p, reference):
        check, unit = f.metadata.get("check"), f.metadata.get("unit", "")
        if check in _SIGNED_CHECKS and size:
            bad = next((v for v in _numbers(value) if not abs(v) <= size * PLAUSIBLE_FACTOR), None)
            if bad is not None:
                err.append(f"key {name!r} = {bad:g} {unit}: implausible, more than {PLAUSIBLE_FACTOR:.0e} times the "
                           f"largest coordinate of the default data ({size:g} {unit}); expected at most "
                           f"{size * PLAUSIBLE_FACTOR:g} {unit} from the origin")
        if check not in _MAGNITUDE_CHECKS:
            continue
        bases = [abs(b) for b in _numbers(base) if b]
        if not bases:
            continue
        lo, hi = min(bases) / PLAUSIBLE_FACTOR, max(bases) * PLAUSIBLE_FACTOR
        bad = next((v for v in _numbers(value) if v and not lo <= abs(v) <= hi), None)
        if bad is not None:
            ref_text = f"{bases[0]:g}" if len(bases) == 1 else f"{min(bases):g} to {max(bases):g}"
            err.append(f"key {name!r} = {bad:g} {unit}: implausible, more than {PLAUSIBLE_FACTOR:.0e} times "
                       f"{'above' if abs(bad) > hi else 'below'} the default data's {ref_text} {unit}; expected "
                       f"{lo:g} to {hi:g} {unit}")
    return err
