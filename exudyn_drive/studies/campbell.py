"""The drive's Campbell diagram: damped eigenvalues of eq. (27) over the forward speed.

At every speed v the drive is linearized afresh (`DriveModel.build`): the creep coefficients
b_ij = f_ij / v, the operating spins (rotor Omega_R = v / r r_G / r_P, hollow shaft, gearbox
wheel and wheelset v / r) in the gyroscopic matrix, and the creepage s0(v) at the same fraction
of the adhesion maximum at every speed, s0(v) = (s0 / s_max(v0)) s_max(v) with the data's
operating point (s0, v0) (the speed series' rule). The branches are followed from speed to
speed by mode-shape correlation (MAC) with the FE's generic tracker `fe.campbell.campbell`,
which also finds and refines the crossings with the excitation lines: rotor 1x, wheelset 1x,
the fault torque's frequency and, when the tooth numbers are given, the gear mesh z_P Omega_R.

Each branch point is labelled by its kinetic-energy shares (`analysis.modes.label`); a mode is a
*whirl of a shaft* when the bending (v, w, theta, psi) of one shaft (rotor, hollow shaft,
wheelset) holds at least `WHIRL_SHARE` of its kinetic energy, and its whirl direction (forward,
backward, mixed) is then that of the orbits of that shaft's nodes (`fe.modal.classify_whirl`,
forward = the sense of the shaft's own spin); other modes have whirl "none".

Speed range: b_ij ~ 1 / v is singular at v = 0 and the adhesion characteristic is defined from
``adhesion.speed_min`` on, so the diagram starts there (`speed_grid` lifts a lower start to it).
A crossing is *lightly damped* when the branch's damping ratio there is below ``zeta_max``
(default 0.2: amplification factor 1 / (2 zeta) above 2.5, API 684's limit below which a
resonance counts as critically damped and needs no separation margin).
"""
from __future__ import annotations

import contextlib
import math
from collections import Counter
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from ..analysis.modes import OVERDAMPED_ZETA, energy_shares, label
from ..drive import dofs
from ..drive.creep import adhesion_law
from ..drive.model import DriveModel
from ..drive.subsystems import operating_spins
from ..errors import DriveInputError
from ..fe.campbell import campbell
from ..fe.modal import Modes, classify_whirl, orbit_kappa, rotor_modes
from ..parameters.schema import DriveParameters

DEFAULT_SPEED_RANGE_KMH = (0.0, 250.0, 50)  # MIN, MAX, N; the start is lifted to adhesion.speed_min
MAX_SPEEDS = 2000  # speeds of one diagram (each a damped eigenvalue solve of the 187-DOF drive)
DEFAULT_F_MAX_HZ = 500.0   # branches: the oscillatory modes below this at the first speed
DEFAULT_ZETA_MAX = 0.2     # lightly damped: zeta < 0.2, amplification factor 1 / (2 zeta) > 2.5 (API 684)
WHIRL_SHARE = 0.5          # a whirl of a shaft: its bending holds >= half of the modal kinetic energy
SPARE = 6                  # candidates beyond the branches at each speed (fe.campbell's spare)
# BLAS threads while the diagram is computed (threadpoolctl, when installed); None: the library's default.
# One eigenvalue problem of the 374 states took 1.7 s with 2 threads on 2 shared cores, 0.2-0.35 s with one.
BLAS_THREADS: int | None = 1

SHAFTS = {"rotor": dofs.ROTOR_SHAFT_NODES, "hollow_shaft": dofs.HOLLOW_NODES, "wheelset": dofs.WHEELSET_NODES}
LINE_NAMES = {"rotor_1x": "rotor 1x", "wheelset_1x": "wheelset 1x", "fault_torque": "fault torque",
              "gear_mesh": "gear mesh"}


@dataclass(frozen=True)
class Crossing:
    """A branch crossing an excitation line: where (km/h, Hz), how damped, which mode."""

    line: str
    branch: int
    speed_kmh: float
    frequency_hz: float
    damping_ratio: float
    label: str
    whirl: str
    lightly_damped: bool


@dataclass(frozen=True)
class DriveCampbell:
    """Branches over speed: frequencies_hz[s, b] (Im lambda / 2 pi), damping_ratios[s, b], real_parts[s, b]
    [1/s], mac[s, b] (MAC of the step into speed s, 1 at the first), labels[s][b], whirl[s][b]; s0[s] the
    creepage at each speed; lines_hz[name][s]; crossings of every branch with every line, by speed."""

    speeds_kmh: np.ndarray
    s0: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    real_parts: np.ndarray
    mac: np.ndarray
    labels: tuple[tuple[str, ...], ...]
    whirl: tuple[tuple[str, ...], ...]
    lines_hz: dict[str, np.ndarray]
    crossings: tuple[Crossing, ...]
    zeta_max: float
    gyroscopic: bool

    @property
    def n_branches(self) -> int:
        return self.frequencies_hz.shape[1]

    def branch_label(self, b: int) -> str:
        """The label branch b carries at most speeds."""
        return Counter(lab[b] for lab in self.labels).most_common(1)[0][0]

    def branch_whirl(self, b: int) -> str:
        return Counter(w[b] for w in self.whirl).most_common(1)[0][0]

    @property
    def lightly_damped_crossings(self) -> tuple[Crossing, ...]:
        return tuple(c for c in self.crossings if c.lightly_damped)


# ---- operating points over speed ----
def creepage_fraction(params: DriveParameters) -> float:
    """s0 / s_max(v0) of the data's operating point (0.355 on the default data)."""
    op = params.operating_point
    return op.s0 / adhesion_law(params).maximum(op.speed)[0]


def creepage_at(params: DriveParameters, speed: float, fraction: float | None = None) -> float:
    """s0(v) = fraction s_max(v) (v in m/s)."""
    fraction = creepage_fraction(params) if fraction is None else fraction
    return fraction * adhesion_law(params).maximum(speed)[0]


def speed_grid(params: DriveParameters, speed_min_kmh: float, speed_max_kmh: float, n: int,
               option: str = "--speed-kmh") -> np.ndarray:
    """N equally spaced speeds [km/h] from max(MIN, adhesion.speed_min) to MAX; bad input names ``option``."""
    ad = params.adhesion
    lo, hi = ad.speed_min * 3.6, ad.speed_max * 3.6
    for name, x in (("MIN", speed_min_kmh), ("MAX", speed_max_kmh)):
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0):
            raise DriveInputError(f"option {option} {name} = {_text(x)}: expected a finite speed >= 0 km/h")
    if not speed_min_kmh < speed_max_kmh:
        raise DriveInputError(f"option {option} MIN = {speed_min_kmh:g}, MAX = {speed_max_kmh:g}: expected MIN < MAX")
    if not (isinstance(n, (int, float)) and math.isfinite(n) and float(n).is_integer() and 2 <= n <= MAX_SPEEDS):
        raise DriveInputError(f"option {option} N = {_text(n)}: expected an integer number of speeds from 2 to "
                              f"{MAX_SPEEDS} (each is a damped eigenvalue solve of the drive)")
    if speed_max_kmh > hi + 1e-9:
        raise DriveInputError(f"option {option} MAX = {speed_max_kmh:g} km/h: above the adhesion characteristic's "
                              f"range, expected <= {hi:g} km/h (adhesion.speed_max)")
    if speed_max_kmh <= lo:
        raise DriveInputError(f"option {option} MAX = {speed_max_kmh:g} km/h: expected above {lo:g} km/h "
                              "(adhesion.speed_min: the creep coefficients b_ij = f_ij / v are singular at v = 0)")
    return np.linspace(max(speed_min_kmh, lo), speed_max_kmh, int(n))


def _text(x) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) else repr(x)


def excitation_lines(params: DriveParameters) -> dict[str, Callable[[float], float]]:
    """Excitation frequencies [rad/s] as functions of the speed v [m/s]; the gear mesh only with z_P given."""
    g = params.gear

    def rotor(v: float) -> float:
        return operating_spins(_at_speed(params, v))[0]

    lines = {"rotor_1x": rotor, "wheelset_1x": lambda v: operating_spins(_at_speed(params, v))[1],
             "fault_torque": lambda v: 2 * math.pi * params.short_circuit.frequency}
    if g.z_P > 0:
        lines["gear_mesh"] = lambda v: g.z_P * rotor(v)
    return lines


def line_title(name: str, params: DriveParameters) -> str:
    """A legend text: 'rotor 1x', 'fault torque 90 Hz', 'gear mesh 23 x rotor'."""
    if name == "fault_torque":
        return f"fault torque {params.short_circuit.frequency:g} Hz"
    if name == "gear_mesh":
        return f"gear mesh {params.gear.z_P:g} x rotor"
    return LINE_NAMES.get(name, name)


def _at_speed(params: DriveParameters, v: float) -> DriveParameters:
    return replace(params, operating_point=replace(params.operating_point, speed=float(v)))


# ---- labels and whirl of one mode ----
def mode_whirl(M: np.ndarray, shape: np.ndarray) -> str:
    """Whirl of the shaft whose bending holds >= WHIRL_SHARE of the kinetic energy, from its nodes' orbits;
    "none" when no shaft's bending does."""
    shares = energy_shares(M, shape)
    bending = {s: shares.get((s, "bending y"), 0.0) + shares.get((s, "bending z"), 0.0) for s in SHAFTS}
    shaft = max(bending, key=bending.get)
    if bending[shaft] < WHIRL_SHARE:
        return "none"
    iv = np.array([dofs.index(f"v_{n}") for n in SHAFTS[shaft]])
    iw = np.array([dofs.index(f"w_{n}") for n in SHAFTS[shaft]])
    a, b = shape[iv], shape[iw]
    return classify_whirl(orbit_kappa(a, b), np.sqrt(np.abs(a) ** 2 + np.abs(b) ** 2), bending[shaft])


@dataclass(frozen=True)
class _Seen:
    """The tracker's candidates at one speed: eigenvalues and shapes (complex64: labels need no more)."""

    eigenvalues: np.ndarray
    shapes: np.ndarray

    def find(self, eigenvalue: complex) -> np.ndarray:
        """The shape of the candidate with this eigenvalue (the tracker's own, bit for bit)."""
        return self.shapes[:, int(np.argmin(np.abs(self.eigenvalues - eigenvalue)))]


def _blas_limit():
    if BLAS_THREADS is None:
        return contextlib.nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(BLAS_THREADS, user_api="blas")


# ---- the diagram ----
def drive_campbell(params: DriveParameters, speeds_kmh: Sequence[float], f_max_hz: float = DEFAULT_F_MAX_HZ,
                   zeta_max: float = DEFAULT_ZETA_MAX, refine: bool = True, lines: Sequence[str] | None = None,
                   progress: Callable[[int], None] | None = None) -> DriveCampbell:
    """The Campbell diagram at ``speeds_kmh`` (within the adhesion characteristic's range).

    Branches: the oscillatory modes (damping ratio below `analysis.modes.OVERDAMPED_ZETA`) whose damped
    frequency is below ``f_max_hz`` at the first speed; refine: crossings by root finding (else linear
    interpolation on the grid); lines: the excitation lines to draw and cross (names of
    `excitation_lines`, default all); progress: called with the number of speeds solved so far. BLAS runs
    on `BLAS_THREADS` threads meanwhile.
    """
    with _blas_limit():
        return _diagram(params, speeds_kmh, f_max_hz, zeta_max, refine, lines, progress)


def _diagram(params: DriveParameters, speeds_kmh: Sequence[float], f_max_hz: float, zeta_max: float, refine: bool,
             lines: Sequence[str] | None, progress: Callable[[int], None] | None) -> DriveCampbell:
    if not isinstance(params, DriveParameters):
        raise DriveInputError(f"params = {type(params).__name__}: expected DriveParameters (load_parameters)")
    for name, x in (("f_max_hz", f_max_hz), ("zeta_max", zeta_max)):
        if isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)):
            raise DriveInputError(f"{name} = {x!r}: expected a number")
    if not isinstance(refine, bool):
        raise DriveInputError(f"refine = {refine!r}: expected True or False")
    if isinstance(lines, str):
        raise DriveInputError(f"lines = {lines!r}: expected a list of line names, e.g. [{lines!r}]")
    if progress is not None and not callable(progress):
        raise DriveInputError(f"progress = {progress!r}: expected a function of the number of speeds solved, or None")
    ad = params.adhesion
    try:
        v_kmh = np.asarray(list(speeds_kmh), dtype=float)
    except (TypeError, ValueError):
        raise DriveInputError(f"speeds_kmh = {speeds_kmh!r}: expected at least 2 finite, strictly increasing speeds "
                              "in km/h") from None
    if v_kmh.ndim != 1 or v_kmh.size < 2 or not np.all(np.isfinite(v_kmh)) or np.any(np.diff(v_kmh) <= 0):
        raise DriveInputError(f"speeds_kmh = {np.asarray(speeds_kmh).tolist()}: expected at least 2 finite, "
                              "strictly increasing speeds in km/h")
    if v_kmh[0] < ad.speed_min * 3.6 - 1e-9 or v_kmh[-1] > ad.speed_max * 3.6 + 1e-9:
        raise DriveInputError(f"speeds_kmh = {v_kmh[0]:g} ... {v_kmh[-1]:g} km/h: expected within the adhesion "
                              f"characteristic's range {ad.speed_min * 3.6:g} to {ad.speed_max * 3.6:g} km/h "
                              "(adhesion.speed_min, speed_max)")
    if not (math.isfinite(f_max_hz) and f_max_hz > 0):
        raise DriveInputError(f"f_max_hz = {f_max_hz!r}: expected a positive frequency in Hz")
    if not (math.isfinite(zeta_max) and 0 < zeta_max <= 1):
        raise DriveInputError(f"zeta_max = {zeta_max!r}: expected a damping ratio in (0, 1]")
    available = excitation_lines(params)
    unknown = [name for name in (lines or ()) if name not in available]
    if unknown:
        raise DriveInputError(f"lines = {list(lines)}: {unknown[0]!r} is not one of {list(available)}"
                              + (" (the gear mesh needs gear.z_P, gear.z_G)" if unknown[0] == "gear_mesh" else ""))
    chosen = {k: f for k, f in available.items() if lines is None or k in lines}
    speeds = np.clip(v_kmh / 3.6, ad.speed_min, ad.speed_max)
    fraction = creepage_fraction(params)
    first = DriveModel.build(params, s0=creepage_at(params, speeds[0], fraction), speed=speeds[0])
    M = first.M   # the mass matrix does not depend on the operating point
    m0 = rotor_modes(M, first.B, np.zeros_like(M), first.K, 0.0)
    n_track = int(np.sum((m0.damping_ratios < OVERDAMPED_ZETA) & (m0.damped_frequencies < 2 * math.pi * f_max_hz)))
    if n_track < 1:
        raise DriveInputError(f"f_max_hz = {f_max_hz:g}: no oscillatory mode below it at {v_kmh[0]:g} km/h")
    seen: dict[float, _Seen] = {}

    def system_at(v: float):
        model = first if v == speeds[0] else DriveModel.build(params, s0=creepage_at(params, v, fraction), speed=v)
        return M, model.B, np.zeros_like(M), model.K

    def keep(m: Modes) -> np.ndarray:
        ok = m.damping_ratios < OVERDAMPED_ZETA
        idx = np.flatnonzero(ok)[:n_track + 2 * SPARE]   # the tracker's candidates (n_modes + spare) and a margin
        seen[m.speed] = _Seen(m.eigenvalues[idx], m.shapes[:, idx].astype(np.complex64))
        if progress is not None:
            progress(len(seen))
        return ok

    diagram = campbell(system_at, speeds, orders=(), n_modes=n_track, lines=chosen, refine=refine, keep=keep,
                       spare=SPARE)
    labels, whirl = [], []
    for k, v in enumerate(speeds):
        shapes = [seen[float(v)].find(lam) for lam in diagram.eigenvalues[k]]
        labels.append(tuple(label(M, x) for x in shapes))
        whirl.append(tuple(mode_whirl(M, x) for x in shapes))
    crossings = []
    for c in diagram.critical_speeds:
        at = seen[c.speed]   # the tracker solved this speed last for this crossing (fe.campbell._crossing)
        zeta = -at.eigenvalues.real / np.abs(at.eigenvalues)   # the tracker's formula: equal bit for bit
        i = int(np.argmin(np.abs(zeta - c.damping_ratio) + 1e-3 * np.abs(at.eigenvalues.imag / c.frequency - 1)))
        x = at.shapes[:, i]
        found = abs(zeta[i] - c.damping_ratio) <= 1e-12   # else the crossing's mode is not among the stored ones
        crossings.append(Crossing(c.line, c.branch, c.speed * 3.6, c.frequency / (2 * math.pi), c.damping_ratio,
                                  label(M, x) if found else "(not identified)", mode_whirl(M, x) if found else "",
                                  c.damping_ratio < zeta_max))
    lam = diagram.eigenvalues
    return DriveCampbell(
        speeds_kmh=speeds * 3.6, s0=np.array([creepage_at(params, v, fraction) for v in speeds]),
        frequencies_hz=lam.imag / (2 * math.pi), damping_ratios=diagram.damping_ratios, real_parts=lam.real,
        mac=diagram.mac, labels=tuple(labels), whirl=tuple(whirl),
        lines_hz={k: v / (2 * math.pi) for k, v in diagram.lines.items()}, crossings=tuple(crossings),
        zeta_max=float(zeta_max), gyroscopic=bool(params.model.gyroscopic))


# ---- tables ----
def branch_rows(d: DriveCampbell) -> list[dict]:
    """One row per speed and branch (CSV headers with units)."""
    return [{"speed [km/h]": float(d.speeds_kmh[k]), "s0 [-]": float(d.s0[k]), "branch [-]": b,
             "frequency [Hz]": float(d.frequencies_hz[k, b]), "damping_ratio [-]": float(d.damping_ratios[k, b]),
             "real_part [1/s]": float(d.real_parts[k, b]), "mac [-]": float(d.mac[k, b]),
             "whirl [-]": d.whirl[k][b], "label [-]": d.labels[k][b]}
            for k in range(len(d.speeds_kmh)) for b in range(d.n_branches)]


def line_rows(d: DriveCampbell) -> list[dict]:
    return [{"speed [km/h]": float(v), **{f"{name} [Hz]": float(f[k]) for name, f in d.lines_hz.items()}}
            for k, v in enumerate(d.speeds_kmh)]


def crossing_rows(d: DriveCampbell) -> list[dict]:
    return [{"line [-]": c.line, "branch [-]": c.branch, "speed [km/h]": c.speed_kmh, "frequency [Hz]": c.frequency_hz,
             "damping_ratio [-]": c.damping_ratio, "lightly_damped [-]": int(c.lightly_damped),
             "whirl [-]": c.whirl, "label [-]": c.label} for c in d.crossings]


def summary(d: DriveCampbell) -> dict:
    """The JSON object: the grid, the branches (label and whirl at most speeds), the crossings."""
    return {"speeds_kmh": d.speeds_kmh.tolist(), "s0": d.s0.tolist(), "zeta_max": d.zeta_max,
            "gyroscopic": d.gyroscopic, "lines_hz": {k: v.tolist() for k, v in d.lines_hz.items()},
            "branches": [{"branch": b, "label": d.branch_label(b), "whirl": d.branch_whirl(b),
                          "frequency_hz": d.frequencies_hz[:, b].tolist(),
                          "damping_ratio": d.damping_ratios[:, b].tolist(), "min_mac": float(d.mac[:, b].min())}
                         for b in range(d.n_branches)],
            "crossings": crossing_rows(d)}
