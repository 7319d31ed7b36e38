"""Exact event-driven propagation of the piecewise-linear drive, eq. (27) or (38).

Within one mesh regime the system is linear and time-invariant, and the short-circuit torque
M(t) = -M0 exp(-a t) sin(Omega t - phase) is the output of a linear generator
z' = [[-a, Omega], [-Omega, -a]] z. The augmented state

    Z = [S x, x', z1, z2, 1]        (y = V x, V the undamped modes of (K, M))

therefore obeys Z' = A_r Z exactly, and Z(t + tau) = expm(A_r tau) Z(t). Modal coordinates,
scaled by S = diag(max(omega, omega_mesh)), keep the norm of A_r near the largest
eigenfrequency instead of |M^-1 K| (1e12 here), which keeps expm well conditioned.

Regime changes (delta = c^T y crossing 0 or -u_G) are located by dyadic bisection of the
step: a step h is split into halves h / 2^j only where delta changes regime (or a cubic
Hermite interpolant of delta says it might inside), down to h / 2^MAX_LEVEL (1e-10 s for
h = 1e-4 s); the event time is the root of the cubic Hermite interpolant of delta inside that
last interval (its error is of order (omega tau)^4 tau, far below 1e-16 s), and the state is
carried across the root exactly: the old regime's Taylor series of the action up to the root,
the new regime's after it.
Transition matrices are computed once per regime and level and cached.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sl

from ..drive.gear import CONTACT, GAP
from .system import PiecewiseLinearSystem
from .trajectory import MeshEvent, Trajectory

MAX_LEVEL = 20  # h / 2^20 = 1e-10 s at h = 1e-4 s
HERMITE_SAMPLES = np.linspace(0.0, 1.0, 9)[1:-1]
HERMITE_SAMPLES_PY = tuple(float(x) for x in HERMITE_SAMPLES)


def _taylor_action(A: np.ndarray, tau: float, Z: np.ndarray) -> np.ndarray:
    """expm(A tau) Z by the Taylor series of the action, for the tiny tau of the finest level."""
    out, term = Z.copy(), Z
    for k in range(1, 30):
        term = (A @ term) * (tau / k)
        out = out + term
        if np.abs(term).max() <= 1e-17 * np.abs(out).max():
            break
    return out


def _hermite_root(d0: float, v0: float, d1: float, v1: float, thr: float) -> float:
    """The root in [0, 1] of the cubic Hermite interpolant of delta - thr (v: rates times tau)."""
    a = 2 * d0 + v0 - 2 * d1 + v1
    b = -3 * d0 - 2 * v0 + 3 * d1 - v1
    roots = np.roots([a, b, v0, d0 - thr])
    real = [x.real for x in roots if abs(x.imag) < 1e-9 and -1e-9 <= x.real <= 1 + 1e-9]
    if not real:
        return (thr - d0) / (d1 - d0) if d1 != d0 else 1.0
    return float(min(max(min(real), 0.0), 1.0))


@dataclass
class _Regime:
    A: np.ndarray
    norm: float
    levels: dict[int, np.ndarray] = field(default_factory=dict)
    powers: list[np.ndarray] | None = None  # (A tau_base)^k / k!
    power_norms: list[float] | None = None
    base: int = 0


class ExactPropagator:
    """Propagates a `PiecewiseLinearSystem` exactly at a fixed output step h."""

    def __init__(self, system: PiecewiseLinearSystem, h: float):
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"output step h = {h}: expected a positive time step in s")
        self.system, self.h = system, float(h)
        w2, V = sl.eigh(system.K, system.M)
        self.V = V
        self.omega = np.sqrt(np.clip(w2, 0.0, None))
        c_m = V.T @ system.c
        omega_mesh = np.sqrt(system.k_G * (c_m @ c_m))
        self.scale = np.maximum(self.omega, omega_mesh)
        self.c_m = c_m
        n = system.n
        self.n = n
        self.N = 2 * n + 3
        # delta and its rate as functionals of Z
        self.ell = np.concatenate([c_m / self.scale, np.zeros(n + 3)])
        self.ell_dot = np.concatenate([np.zeros(n), c_m, np.zeros(3)])
        self._regimes: dict[int, _Regime] = {}

    # ---- the regime matrices ----
    def _regime(self, r: int) -> _Regime:
        if r not in self._regimes:
            s = self.system
            K_r, f_r = s.regime_matrices(r)
            V, S, n = self.V, self.scale, self.n
            Km = V.T @ K_r @ V
            A = np.zeros((self.N, self.N))
            A[:n, n:2 * n] = np.diag(S)
            A[n:2 * n, :n] = -Km / S[None, :]
            A[n:2 * n, n:2 * n] = -V.T @ s.B @ V
            A[n:2 * n, 2 * n] = -s.torque.M0 * (V.T @ s.load_shape)
            A[n:2 * n, 2 * n + 2] = V.T @ f_r
            a, Om = s.torque.decay, s.torque.Omega
            A[2 * n:2 * n + 2, 2 * n:2 * n + 2] = [[-a, Om], [-Om, -a]]
            self._regimes[r] = _Regime(A, float(np.abs(A).sum(axis=0).max()))
        return self._regimes[r]

    def _phi(self, reg: _Regime, level: int) -> np.ndarray:
        """expm(A h / 2^level), cached.

        At the base level L, the first with |A tau|_1 < 1/2, the Taylor terms (A tau_L)^k / k!
        are computed once; every finer level is the same series with the scalars 2^-(j-L) k
        (sums of stored matrices, no products), and coarser levels are squared up from L
        (scaling and squaring, as in expm).
        """
        if level in reg.levels:
            return reg.levels[level]
        if reg.powers is None:
            reg.base = max(0, int(np.ceil(np.log2(max(reg.norm * self.h / 0.5, 1.0)))))
            while reg.norm * self.h / 2.0**reg.base >= 0.5:
                reg.base += 1
            At = reg.A * (self.h / 2.0**reg.base)
            term = np.eye(At.shape[0])
            reg.powers = [term]
            for k in range(1, 40):
                term = term @ At / k
                reg.powers.append(term)
                if np.abs(term).sum(axis=0).max() < 1e-17:
                    break
            reg.power_norms = [float(np.abs(P).sum(axis=0).max()) for P in reg.powers]
        L = reg.base
        if level >= L:
            scale = 2.0 ** (L - level)
            out = np.zeros_like(reg.powers[0])
            for k, (P, nk) in enumerate(zip(reg.powers, reg.power_norms)):
                if k and nk * scale**k < 1e-17:
                    break
                out += P * scale**k
            reg.levels[level] = out
            return out
        self._phi(reg, L)
        for i in range(L - 1, level - 1, -1):
            if i not in reg.levels:
                reg.levels[i] = reg.levels[i + 1] @ reg.levels[i + 1]
        return reg.levels[level]

    def _step(self, reg: _Regime, level: int, Z: np.ndarray) -> np.ndarray:
        return self._phi(reg, level) @ Z

    # ---- regime logic ----
    def _maybe_crosses(self, r: int, Z0: np.ndarray, Z1: np.ndarray, tau: float) -> tuple[bool, int]:
        """(needs splitting, regime at the end)."""
        if not self.system.backlash:
            return False, CONTACT
        d0, d1 = self.ell @ Z0, self.ell @ Z1
        r1 = self.system.regime_of(d1)
        if r1 != r:
            return True, r1
        v0, v1 = float(self.ell_dot @ Z0) * tau, float(self.ell_dot @ Z1) * tau
        d0, d1 = float(d0), float(d1)
        u = self.system.u_G
        lo, hi = {CONTACT: (0.0, np.inf), GAP: (-u, 0.0)}.get(r, (-np.inf, -u))
        for th in HERMITE_SAMPLES_PY:  # plain floats: this runs every step
            dh = (2 * th**3 - 3 * th**2 + 1) * d0 + (th**3 - 2 * th**2 + th) * v0 + \
                (-2 * th**3 + 3 * th**2) * d1 + (th**3 - th**2) * v1
            if not (lo <= dh < hi if r == GAP else (dh >= lo if r == CONTACT else dh < hi)):
                return True, r1
        return False, r1

    def _advance(self, Z: np.ndarray, r: int, level: int, t0: float, events: list) -> tuple[np.ndarray, int]:
        reg = self._regime(r)
        tau = self.h / 2.0**level
        Z1 = self._step(reg, level, Z)
        split, r1 = self._maybe_crosses(r, Z, Z1, tau)
        if not split:
            return Z1, r
        if level >= MAX_LEVEL:
            if r1 == r:  # a crossing and return inside 1e-10 s: a graze, below resolution
                return Z1, r
            thr = 0.0 if GAP in (r, r1) and CONTACT in (r, r1) else -self.system.u_G
            frac = _hermite_root(self.ell @ Z, (self.ell_dot @ Z) * tau, self.ell @ Z1,
                                 (self.ell_dot @ Z1) * tau, thr)
            events.append(MeshEvent(t0 + frac * tau, r, r1))
            # switch at the root itself: old regime up to it, new regime after it
            Zr = _taylor_action(reg.A, frac * tau, Z)
            return _taylor_action(self._regime(r1).A, (1.0 - frac) * tau, Zr), r1
        Zh, rh = self._advance(Z, r, level + 1, t0, events)
        return self._advance(Zh, rh, level + 1, t0 + 0.5 * tau, events)

    # ---- public ----
    def initial_state(self, y0: np.ndarray, yd0: np.ndarray) -> np.ndarray:
        s = self.system
        x0 = self.V.T @ (s.M @ y0)
        xd0 = self.V.T @ (s.M @ yd0)
        ph = s.torque.phase
        return np.concatenate([self.scale * x0, xd0, [np.sin(-ph), np.cos(-ph), 1.0]])

    def run(self, t_end: float, y0: np.ndarray | None = None, yd0: np.ndarray | None = None) -> Trajectory:
        """Propagate from t = 0 to t_end; output every h (t_end rounded to a whole step)."""
        s = self.system
        t_wall = _time.perf_counter()
        y0 = s.y0 if y0 is None else y0
        yd0 = np.zeros(s.n) if yd0 is None else yd0
        n_steps = int(round(t_end / self.h))
        Z = self.initial_state(y0, yd0)
        r = s.regime_of(float(self.ell @ Z))
        self.divergence_limit = 1e3 * max(s.u_G, abs(float(self.ell @ Z)), 1e-9)
        out = np.empty((self.N, n_steps + 1))
        out[:, 0] = Z
        events: list[MeshEvent] = []
        complete, message, k = True, "", 0
        for k in range(1, n_steps + 1):
            Z, r = self._advance(Z, r, 0, (k - 1) * self.h, events)
            if not np.all(np.isfinite(Z)):
                complete, message = False, f"diverged: state not finite at t = {k * self.h:.6g} s"
                break
            d = abs(float(self.ell @ Z))
            if d > self.divergence_limit:
                complete = False
                message = (f"diverged: mesh deformation |delta| = {d:.3g} m at t = {k * self.h:.6g} s exceeds "
                           f"{self.divergence_limit:.3g} m (1000 x max(u_G, |delta_0|))")
                out[:, k] = Z
                k += 1
                break
            out[:, k] = Z
        else:
            k = n_steps + 1
        out = out[:, :k]
        n = self.n
        x = out[:n] / self.scale[:, None]
        y = self.V @ x
        yd = self.V @ out[n:2 * n]
        t = np.arange(k) * self.h
        info = {"h": self.h, "steps": k - 1, "regimes_used": sorted(self._regimes),
                "cached_levels": {int(r): sorted(reg.levels) for r, reg in self._regimes.items()},
                "wall_time_s": _time.perf_counter() - t_wall}
        return Trajectory(t=t, y=y, yd=yd, events=tuple(events), solver="exact", info=info,
                          complete=complete, message=message)


def propagate_exact(system: PiecewiseLinearSystem, t_end: float, h: float = 1e-4,
                    y0: np.ndarray | None = None, yd0: np.ndarray | None = None) -> Trajectory:
    """Exact solution of the piecewise-linear system on [0, t_end] at output step h."""
    return ExactPropagator(system, h).run(t_end, y0, yd0)
