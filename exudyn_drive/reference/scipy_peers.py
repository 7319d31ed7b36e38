"""The same piecewise-linear equations solved by `scipy.integrate.solve_ivp`: the peers of the benchmark.

First-order form X = [y, y'] of `system.PiecewiseLinearSystem` (eq. 27 or 38),

    y'' = M^-1 (f_r + s M(t) - K_r y - B y'),     (K_r, f_r) of the mesh regime r,

integrated regime by regime: event functions delta = 0 and delta = -u_G (with the direction
that leaves the current regime) end a segment, and the integration restarts at the event in
the new regime; each regime's Jacobian is the constant [[0, I], [-M^-1 K_r, -M^-1 B]]. The
absolute tolerance of each state is rtol times its scale (`_atol`). This is what a Python user
would set up instead of the exact propagator; the benchmark times it and measures its error.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl
from scipy.integrate import solve_ivp

from ..drive.gear import BACK_FLANK, CONTACT, GAP, MeshEvent
from .system import PiecewiseLinearSystem
from .trajectory import Trajectory

METHODS = ("RK45", "Radau", "BDF", "LSODA")
IMPLICIT = ("Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class _Regime:
    MK: np.ndarray  # M^-1 K_r
    f: np.ndarray  # M^-1 f_r
    jac: np.ndarray


def _atol(system: PiecewiseLinearSystem, rtol: float) -> np.ndarray:
    """rtol times a scale per state: |y0_i| (at least 1e-3 of max |y0|) for y, that times 1e3 1/s for y'."""
    y0 = np.abs(system.y0)
    scale = np.maximum(y0, 1e-3 * max(float(y0.max()), 1e-12))
    return rtol * np.concatenate([scale, 1e3 * scale])


def gear_force(system: PiecewiseLinearSystem, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """Mesh force k_G delta + Delta F(delta) + b_G delta' [N] (eq. 28-29) from the system's coordinates."""
    d, dd = system.c @ y, system.c @ yd
    return system.k_G * d + system.correction(d) + system.b_G * dd


def solve_scipy(system: PiecewiseLinearSystem, t_end: float, output_step: float = 1e-4, method: str = "Radau",
                rtol: float = 1e-8, max_wall_s: float | None = None) -> Trajectory:
    """Integrate with `solve_ivp(method)`; output every ``output_step``; events located by solve_ivp.

    max_wall_s: stop after this wall time (the trajectory then ends early, ``complete`` False).
    """
    if method not in METHODS:
        raise ValueError(f"method = {method!r}: expected one of {METHODS}")
    t_wall = time.perf_counter()
    n = system.n
    Minv_B = sl.solve(system.M, system.B, assume_a="pos")
    Minv_s = sl.solve(system.M, system.load_shape, assume_a="pos")
    regimes = {}
    for r in ((CONTACT, GAP, BACK_FLANK) if system.backlash else (CONTACT,)):
        K_r, f_r = system.regime_matrices(r)
        MK = sl.solve(system.M, K_r, assume_a="pos")
        jac = np.block([[np.zeros((n, n)), np.eye(n)], [-MK, -Minv_B]])
        regimes[r] = _Regime(MK, sl.solve(system.M, f_r, assume_a="pos"), jac)
    c, u, torque = system.c, system.u_G, system.torque

    def rhs(reg: _Regime):
        def f(t, X):
            y, v = X[:n], X[n:]
            return np.concatenate([v, reg.f + Minv_s * torque(t) - reg.MK @ y - Minv_B @ v])
        return f

    def event(thr: float, direction: float):
        def g(t, X):
            return c @ X[:n] - thr
        g.terminal, g.direction = True, direction
        return g

    leaving = {CONTACT: [(event(0.0, -1.0), GAP)],
               GAP: [(event(0.0, 1.0), CONTACT), (event(-u, -1.0), BACK_FLANK)],
               BACK_FLANK: [(event(-u, 1.0), GAP)]}
    n_out = int(round(t_end / output_step))
    grid = np.arange(n_out + 1) * output_step
    X = np.concatenate([system.y0, np.zeros(n)])
    r = system.regime_of(float(c @ system.y0))
    t0, out, events, message = 0.0, [X[:, None]], [], ""
    atol = _atol(system, rtol)
    chunk = t_end if max_wall_s is None else max(output_step, t_end / 200)
    while t0 < grid[-1] - 1e-15:
        if max_wall_s is not None and time.perf_counter() - t_wall > max_wall_s:
            message = f"stopped at t = {t0:.6g} s after {max_wall_s:g} s of wall time"
            break
        t1 = min(grid[-1], t0 + chunk)
        reg = regimes[r]
        evs = leaving[r] if system.backlash else []
        sel = (grid > t0 + 1e-15) & (grid <= t1 + 1e-15)
        kw = {} if method not in IMPLICIT else \
            {"jac": (lambda t, X, J=reg.jac: J) if method == "LSODA" else reg.jac}  # LSODA takes a callable
        sol = solve_ivp(rhs(reg), (t0, t1), X, method=method, t_eval=grid[sel], rtol=rtol, atol=atol,
                        events=[g for g, _ in evs] or None, **kw)
        if sol.status < 0:
            message = f"{method}: {sol.message} at t = {t0:.6g} s"
            break
        if np.size(sol.y):
            out.append(np.asarray(sol.y))
        if sol.status == 1:  # an event: restart there in the new regime
            i = next(i for i, te in enumerate(sol.t_events) if te.size)
            t0, X = float(sol.t_events[i][0]), sol.y_events[i][0].copy()
            r1 = evs[i][1]
            events.append(MeshEvent(t0, r, r1))
            r = r1
        else:
            t0, X = t1, sol.y[:, -1].copy()
    Y = np.hstack(out)
    nt = Y.shape[1]
    return Trajectory(t=grid[:nt], y=Y[:n], yd=Y[n:], events=tuple(events), solver=f"scipy_{method}",
                      info={"rtol": rtol, "wall_time_s": time.perf_counter() - t_wall},
                      complete=not message, message=message)


def compare(reference: Trajectory, other: Trajectory, system: PiecewiseLinearSystem) -> dict:
    """Error of ``other`` against ``reference`` on the common output grid.

    gear_force_rel: max |F - F_ref| / max |F_ref| over the samples both have; event_time_s: the largest
    event-time difference over the common events (None if the sequences of regimes differ).
    """
    nt = min(reference.t.size, other.t.size)
    F_ref = gear_force(system, reference.y[:, :nt], reference.yd[:, :nt])
    F = gear_force(system, other.y[:, :nt], other.yd[:, :nt])
    a, b = reference.events, other.events
    if reference.t.size > nt:
        a = tuple(e for e in a if e.time <= other.t[nt - 1])
    same = len(a) == len(b) and all((x.before, x.after) == (y.before, y.after) for x, y in zip(a, b))
    return {"gear_force_rel": float(np.abs(F - F_ref).max() / np.abs(F_ref).max()),
            "event_time_s": float(max((abs(x.time - y.time) for x, y in zip(a, b)), default=0.0)) if same else None,
            "events": len(b), "events_reference": len(a), "t_reached_s": float(other.t[nt - 1])}
