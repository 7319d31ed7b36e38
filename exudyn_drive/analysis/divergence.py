"""Divergence by energy: the mechanical energy grows beyond what the work of the forces explains.

At the samples t_k of a run: E_k the mechanical energy (kinetic, strain, mesh potential), W_k the
work of the loads (motor torque, constant loads, and the creep forces where they are counted as
external), D_k the energy the damping took out (negative where damping feeds energy, as the
creep damping does on the falling branch of the adhesion characteristic). The exact motion has
E_k - E_0 = W_k - D_k, hence E_k - E_0 <= |W_k| + |D_k|. A run has diverged at the first sample
where E_k is not finite or

    E_k - E_0 > G (max_{j <= k} (|W_j| + |D_j|) + |E_0|),     G = `GROWTH_FACTOR` = 10:

the energy grew to ten times what all the work and the start energy can account for. The
integrals are trapezoidal sums over the samples, and G leaves room for their error on coarse
output grids. Measured, the largest (E_k - E_0) / (bound + |E_0|) of a run: 0.45-0.51 on the
default data at output rates from 200 Hz to 50 kHz (0.14 at 50 Hz), on the matrix engine and the
Exudyn engine (also with a rigid stator, Craig-Bampton bodies, nonlinear creep); 1.0 for a run
on the falling branch whose growth the negative creep damping feeds. So a motion that the
forces feed (a physical instability) is never stopped, and a numerical blow-up is stopped
within a few samples of its start (exponential growth passes the factor 10 quickly).
"""
from __future__ import annotations

import numpy as np

GROWTH_FACTOR = 10.0


class EnergyMonitor:
    """The criterion over a run's samples, fed in chunks (the first chunk starts with sample 0)."""

    def __init__(self, factor: float = GROWTH_FACTOR):
        self.factor = factor
        self.n = 0  # samples seen
        self.E0 = self.W = self.D = self.bound = 0.0
        self.last: tuple[float, float, float] | None = None  # t, P_in, P_d of the last sample

    def update(self, t: np.ndarray, E: np.ndarray, P_in: np.ndarray, P_d: np.ndarray) -> int | None:
        """Index (over all samples seen) of the first sample that breaks the criterion, or None."""
        t, E, P_in, P_d = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (t, E, P_in, P_d))
        if t.size == 0:
            return None
        if self.last is None:
            self.E0 = float(E[0])
            tt, pi, pd = t, P_in, P_d
            W0, D0 = 0.0, 0.0
        else:
            tt = np.concatenate([[self.last[0]], t])
            pi = np.concatenate([[self.last[1]], P_in])
            pd = np.concatenate([[self.last[2]], P_d])
            W0, D0 = self.W, self.D
        dt = np.diff(tt)
        W = W0 + np.cumsum(0.5 * dt * (pi[1:] + pi[:-1]))
        D = D0 + np.cumsum(0.5 * dt * (pd[1:] + pd[:-1]))
        if self.last is None:
            W, D = np.concatenate([[0.0], W]), np.concatenate([[0.0], D])
        with np.errstate(invalid="ignore", over="ignore"):
            bound = np.maximum.accumulate(np.concatenate([[self.bound], np.abs(W) + np.abs(D)]))[1:]
            limit = self.factor * (bound + abs(self.E0))
            bad = ~np.isfinite(E) | ~np.isfinite(W) | ~np.isfinite(D) | (E - self.E0 > limit)
        start = self.n
        self.n += t.size
        if bad.any():
            return start + int(np.argmax(bad))
        self.W, self.D, self.bound = float(W[-1]), float(D[-1]), float(bound[-1])
        self.last = (float(t[-1]), float(P_in[-1]), float(P_d[-1]))
        return None


def first_energy_growth(t: np.ndarray, E: np.ndarray, P_in: np.ndarray, P_d: np.ndarray,
                        factor: float = GROWTH_FACTOR) -> int | None:
    """The first sample of a whole run that breaks the criterion, or None."""
    return EnergyMonitor(factor).update(t, E, P_in, P_d)


def growth_message(t_k: float, E_k: float, E_0: float) -> str:
    """Why a run stopped at t_k."""
    if not np.isfinite(E_k):
        return f"diverged: the mechanical energy is not finite at t = {t_k:.6g} s"
    return (f"diverged: the mechanical energy grew by {E_k - E_0:.3g} J by t = {t_k:.6g} s, more than "
            f"{GROWTH_FACTOR:g} times what the work of the loads and the damping and the start energy "
            f"({E_0:.3g} J) can account for")
