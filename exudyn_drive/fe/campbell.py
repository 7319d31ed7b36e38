"""Campbell diagram of any rotor model given as matrices over speed, branches followed by MAC.

``campbell(system_at, speeds, ...)`` takes a callable ``speed -> (M, D, G, K)`` (the equations
M q'' + (D + speed G) q' + K q = 0; D and K may depend on the speed, e.g. through bearings),
computes the modes at each speed, follows each branch from one speed to the next by the modal
assurance criterion (MAC, optimal one-to-one assignment), and finds where a branch's damped
natural frequency crosses an excitation line: ``orders`` (multiples k of the speed, "k x") or
any ``lines`` given as callables of the speed.  Crossings are located on the grid by sign change
and refined by root finding on the branch followed by MAC from the grid point below.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import DriveInputError
from .modal import Modes, mac, rotor_modes

SystemAt = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
Line = Callable[[float], float]


@dataclass(frozen=True)
class CriticalSpeed:
    """A branch crossing an excitation line: speed (rad/s), frequency (rad/s) = line value there."""

    line: str
    branch: int
    speed: float
    frequency: float
    whirl: str
    damping_ratio: float


@dataclass(frozen=True)
class Campbell:
    """Branches over speed: eigenvalues[s, b] (1/s), whirl[s][b], kinds[s][b], mac[s, b] (MAC of the
    step from speed s - 1 to s, 1 at s = 0), lines (name -> rad/s at each speed), critical speeds."""

    speeds: np.ndarray
    eigenvalues: np.ndarray
    whirl: tuple[tuple[str, ...], ...]
    kinds: tuple[tuple[str, ...], ...]
    mac: np.ndarray
    lines: dict[str, np.ndarray]
    critical_speeds: tuple[CriticalSpeed, ...]

    @property
    def frequencies(self) -> np.ndarray:
        """Damped natural frequencies Im lambda (rad/s), (n_speeds, n_branches)."""
        return self.eigenvalues.imag

    @property
    def damping_ratios(self) -> np.ndarray:
        return -self.eigenvalues.real / np.abs(self.eigenvalues)


def check_speeds(speeds: Sequence[float], name: str = "speeds") -> np.ndarray:
    """Finite, >= 0, strictly increasing, at least 2 values; else DriveInputError naming ``name``."""
    try:
        s = np.asarray(speeds, dtype=float)
    except (TypeError, ValueError):
        raise DriveInputError(f"{name} = {speeds!r}: expected a list of numbers (rad/s)") from None
    if s.ndim != 1 or s.size < 2:
        raise DriveInputError(f"{name}: expected at least 2 speeds, got {speeds!r}")
    if not np.all(np.isfinite(s)) or np.any(s < 0.0):
        raise DriveInputError(f"{name} = {s.tolist()}: expected finite speeds >= 0 rad/s")
    if np.any(np.diff(s) <= 0.0):
        raise DriveInputError(f"{name} = {s.tolist()}: expected strictly increasing speeds")
    return s


def _excitations(orders: Sequence[float], lines: Mapping[str, Line] | None) -> dict[str, Line]:
    out: dict[str, Line] = {}
    for k in orders:
        if not (isinstance(k, (int, float)) and math.isfinite(k) and k > 0):
            raise DriveInputError(f"orders: {k!r} is not a positive, finite multiple of the speed")
        out[f"{k:g}x"] = (lambda s, k=float(k): k * s)
    for name, f in (lines or {}).items():
        if not callable(f):
            raise DriveInputError(f"lines[{name!r}] must be a callable speed -> frequency (rad/s)")
        out[str(name)] = f
    return out


def campbell(system_at: SystemAt, speeds: Sequence[float], orders: Sequence[float] = (1.0,),
             n_modes: int = 6, lines: Mapping[str, Line] | None = None, refine: bool = True,
             whirl_pairs: Sequence[tuple[int, int]] = (), groups: Sequence[str] | None = None,
             keep: Callable[[Modes], np.ndarray] | None = None, spare: int = 6) -> Campbell:
    """Follow the lowest ``n_modes`` oscillatory modes at speeds[0] over ``speeds`` (rad/s).

    keep: optional filter ``Modes -> boolean mask`` applied at every speed (e.g. lateral modes
    only); spare: extra candidates at each speed so that a branch can be followed past others.
    """
    s = check_speeds(speeds)
    if int(n_modes) != n_modes or n_modes < 1:
        raise DriveInputError(f"n_modes = {n_modes!r}: expected a positive integer")
    excit = _excitations(orders, lines)

    def modes_at(speed: float) -> Modes:
        M, D, G, K = system_at(speed)
        m = rotor_modes(M, D, G, K, speed, whirl_pairs, groups)
        return m.select(keep(m)) if keep is not None else m

    first = modes_at(float(s[0]))
    if len(first) < n_modes:
        raise DriveInputError(f"n_modes = {n_modes}: the model has only {len(first)} oscillatory modes")
    cur = first.select(range(n_modes))
    lam, whirl, kinds, quality = [cur.eigenvalues], [cur.whirl], [cur.kinds], [np.ones(n_modes)]
    shapes = [cur.shapes]
    for speed in s[1:]:
        cand = modes_at(float(speed))
        if len(cand) < n_modes:
            raise DriveInputError(f"n_modes = {n_modes}: at speed {speed:g} rad/s the model has only "
                                  f"{len(cand)} oscillatory modes to follow")
        cand = cand.select(range(min(len(cand), n_modes + spare)))
        pick, q = _follow(shapes[-1], cand)
        step = cand.select(pick)
        lam.append(step.eigenvalues)
        whirl.append(step.whirl)
        kinds.append(step.kinds)
        quality.append(q)
        shapes.append(step.shapes)
    eig = np.array(lam)
    line_values = {name: np.array([f(float(v)) for v in s]) for name, f in excit.items()}
    crit = []
    for name, f in excit.items():
        for b in range(n_modes):
            g = eig[:, b].imag - line_values[name]
            for k in range(len(s) - 1):
                if g[k] == 0.0 or g[k] * g[k + 1] < 0.0:
                    crit.append(_crossing(name, f, b, s, k, g, shapes[k][:, b], modes_at, refine))
            if g[-1] == 0.0:
                crit.append(_crossing(name, f, b, s, len(s) - 1, g, shapes[-1][:, b], modes_at, False))
    crit.sort(key=lambda c: (c.speed, c.frequency))
    return Campbell(s, eig, tuple(whirl), tuple(kinds), np.array(quality), line_values, tuple(crit))


def _follow(previous: np.ndarray, cand: Modes) -> tuple[np.ndarray, np.ndarray]:
    """For each previous branch shape the candidate with the best MAC (one-to-one)."""
    m = mac(previous, cand.shapes)
    from scipy.optimize import linear_sum_assignment  # here: importing scipy.optimize costs a sweep worker 0.3-0.7 s

    rows, cols = linear_sum_assignment(-m)
    pick = np.empty(previous.shape[1], dtype=int)
    pick[rows] = cols
    return pick, m[np.arange(previous.shape[1]), pick]


def _branch_at(speed: float, shape: np.ndarray, modes_at: Callable[[float], Modes]) -> Modes:
    m = modes_at(speed)
    return m.select([int(np.argmax(mac(shape[:, None], m.shapes)[0]))])


def _crossing(name: str, line: Line, b: int, s: np.ndarray, k: int, g: np.ndarray, shape: np.ndarray,
              modes_at: Callable[[float], Modes], refine: bool) -> CriticalSpeed:
    t = 0.0 if g[k] == 0.0 else g[k] / (g[k] - g[k + 1])
    speed = float(s[k] + t * (s[min(k + 1, len(s) - 1)] - s[k]))   # linear interpolation on the grid
    if refine and g[k] != 0.0:
        import scipy.optimize as so  # here, not at import (as linear_sum_assignment)

        def gap(v: float) -> float:
            return float(_branch_at(v, shape, modes_at).eigenvalues.imag[0] - line(v))
        try:
            speed = float(so.brentq(gap, float(s[k]), float(s[k + 1]), xtol=1e-12 * float(s[k + 1]),
                                    rtol=1e-12))
        except ValueError:   # the branch followed by MAC alone changes sign differently: keep the grid value
            pass
    m = _branch_at(speed, shape, modes_at)
    return CriticalSpeed(name, b, speed, float(line(speed)), m.whirl[0], float(m.damping_ratios[0]))
