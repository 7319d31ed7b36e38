"""Implicit time integration of eq. (27)/(38): Newmark (average acceleration) and HHT-alpha.

The system (see `PiecewiseLinearSystem`)

    M y'' + B y' + K y + Delta F(c^T y) c = f_c + s M(t)

is advanced with a fixed step h. The mesh correction Delta F is piecewise linear in the scalar
delta = c^T y, so every step is a linear solve with the contact effective matrix (factored once
per run) plus a scalar semi-smooth Newton iteration for delta; the gap tangent K - k_G c c^T
enters as a rank-one Sherman-Morrison update (see `integrate_implicit`).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.linalg.lapack import dgetrs

from ..analysis.divergence import EnergyMonitor, growth_message
from ..drive.gear import CONTACT, GAP, mesh_correction, mesh_correction_potential, mesh_regime
from ..drive.ops import SCALAR
from ..errors import DriveInputError
from .system import PiecewiseLinearSystem, matvec_operator
from .trajectory import MeshEvent, Trajectory

METHODS = ("newmark", "hht")
ENERGY_CHUNK = 64  # output samples between two checks of the energy criterion

def _torque_samples(torque, t: np.ndarray) -> np.ndarray:
    """M(t_k) at all step times (vectorised if the torque allows it)."""
    try:
        values = np.asarray(torque(t), dtype=float)
        return np.array(np.broadcast_to(values, t.shape), dtype=float)
    except (TypeError, ValueError):
        return np.array([float(torque(tk)) for tk in t])


def _start_only(y: np.ndarray, v: np.ndarray, method: str, h: float, message: str) -> Trajectory:
    """A run stopped before its first step: the start state and the reason."""
    return Trajectory(t=np.zeros(1), y=y[:, None].copy(), yd=v[:, None].copy(), events=(), solver=f"implicit-{method}",
                      info={"steps": 0, "newton_iterations": 0, "factorizations": 0, "h": h}, complete=False,
                      message=message)


def _energy_growth(monitor: EnergyMonitor, T: np.ndarray, energy: np.ndarray, lo: int, hi: int) -> tuple[int, str] | None:
    """(first sample, reason) if the samples lo:hi break the energy criterion (`analysis.divergence`).

    ``energy``: rows E, P_in, P_d per output sample (`PiecewiseLinearSystem.energy_terms`), computed
    with the step's matrix-vector products as the samples are stored (a matrix product over a chunk
    would wake the BLAS threads, which then compete with the steps: measured 60 % slower at 187 DOF).
    """
    j = monitor.update(T[lo:hi], energy[0, lo:hi], energy[1, lo:hi], energy[2, lo:hi])
    if j is None:
        return None
    return j, growth_message(float(T[j]), float(energy[0, j]), monitor.E0)


def integrate_implicit(system: PiecewiseLinearSystem, t_end: float, h: float, y0: np.ndarray | None = None,
                       yd0: np.ndarray | None = None, method: str = "newmark", alpha: float = 0.0,
                       output_every: int = 1, max_newton: int = 30, tol: float = 1e-12) -> Trajectory:
    """Integrate ``system`` from t = 0 to ``t_end`` with a fixed step (implicit, unconditionally stable).

    Methods
    -------
    ``"newmark"``: average-acceleration Newmark (trapezoidal rule), beta = 1/4, gamma = 1/2.
    Second-order accurate, no numerical damping (a linear undamped system keeps its energy
    exactly; the only error is a period elongation of O((omega h)^2)).

    ``"hht"``: Hilber-Hughes-Taylor alpha method with ``alpha`` in [-1/3, 0], beta = (1 - alpha)^2/4,
    gamma = 1/2 - alpha; the internal and external forces are taken as (1 + alpha) F_{n+1} - alpha F_n.
    Second-order accurate for every alpha in the range, with high-frequency dissipation: the
    spectral radius for omega h -> infinity is (1 + alpha)/(1 - alpha) (1/2 at alpha = -1/3),
    while the dissipation of the resolved modes is O((omega h)^3). alpha = 0 is Newmark.

    Both stay second order with the backlash mesh, because Delta F is continuous (only its slope
    jumps): the step that crosses a regime boundary has an O(h^2) local error, and a finite
    number of crossings keeps the global error O(h^2).

    Nonlinear mesh
    --------------
    The unknown of a step is the increment Delta = y_{n+1} - y_pred over the Newmark predictor.
    With S_0 = M/(beta h^2) + (1 + alpha) gamma/(beta h) B + (1 + alpha) K (the effective matrix of
    the contact regime, LU-factored once per run with LAPACK getrf/getrs) the residual is

        R(Delta) = S_0 Delta + R_lin + (1 + alpha) Delta F(delta) c,    delta = c^T (y_pred + Delta),

    so Delta = w - (1 + alpha) Delta F(delta) p with w = -S_0^{-1} R_lin (one solve per step) and
    p = S_0^{-1} c (once per run). A semi-smooth Newton step on R with the regime tangent
    S_r = S_0 - (1 + alpha) k_G c c^T (gap) or S_0 (contact, back flank) is, by Sherman-Morrison,
    S_r^{-1} = S_0^{-1} + (1 + alpha) k_G p p^T / (1 - kappa), kappa = (1 + alpha) k_G c^T p, which
    reduces the iteration exactly to the scalar semi-smooth Newton iteration on

        phi(delta) = delta + (1 + alpha) (c^T p) Delta F(delta) - c^T (y_pred + w) = 0

    (slope 1 in contact and back flank, 1 - kappa in the gap). It starts at the previous delta and
    stops when the regime of the new iterate equals the regime whose tangent produced it and
    the update is below ``tol`` relative to the size of the terms of phi; since R is linear in
    each regime, this takes two iterations per step unless the regime changes. No matrix is
    refactored during the run. kappa < 1 makes phi monotone and the step's solution unique; it
    holds for any h when the stiffness without the mesh, K - k_G c c^T, is positive semi-definite
    (the drive: kappa = 0.006 at h = 1e-5, 0.92 at h = 1e-3); otherwise the run stops at the
    first gap iterate with a message.

    Events
    ------
    Each regime change between two steps is recorded as a `MeshEvent`; its time is located by
    linear interpolation of delta between the two steps (a crossing of both boundaries in one
    step gives two events, in order). A fixed-step implicit scheme cannot do better: the switch
    is not resolved inside the step, so the event times are accurate to O(h^2) only where
    delta' is not small, and grazing contacts (delta' ~ 0 at the boundary) may be missed.

    Parameters
    ----------
    t_end, h : the end time and the requested step; the step used is t_end / N with
        N = ceil(t_end / h) steps, so the run ends exactly at t_end (``info["h"]``).
    y0, yd0 : the start state at t = 0 (default ``system.y0`` and zero velocity); the start
        acceleration is solved from the equation of motion at t = 0 (one solve with M).
    output_every : store every k-th step (t = 0 and the last step are always stored).
    max_newton, tol : the semi-smooth Newton limits (per step).

    Returns
    -------
    `Trajectory` with t (nt,), y and yd (n, nt), the mesh events, ``solver`` "implicit-newmark" or
    "implicit-hht" and info = {"steps", "newton_iterations", "factorizations", "h"}
    (``factorizations`` counts factorizations of the effective matrix: 1 per run). If the state
    becomes non-finite, the Newton iteration fails, the energy grows beyond the work of the forces
    (`analysis.divergence`, checked every `ENERGY_CHUNK` output samples, Newmark only: HHT's start
    overshoots the energy of unresolved modes by design, then dissipates it) or the effective or mass
    matrix cannot be factored, the run stops and returns the states so far with ``complete=False``
    and a ``message`` naming the time and the cause.
    """
    if method not in METHODS:
        raise DriveInputError(f"method = {method!r}: expected one of {METHODS}")
    alpha = float(alpha)
    if method == "newmark":
        if alpha != 0.0:
            raise DriveInputError(f"alpha = {alpha}: the Newmark method has no alpha, use method='hht'")
        beta, gamma = 0.25, 0.5
    else:
        if not -1.0 / 3.0 <= alpha <= 0.0:
            raise DriveInputError(f"alpha = {alpha}: HHT needs alpha in [-1/3, 0]")
        beta, gamma = (1.0 - alpha) ** 2 / 4.0, 0.5 - alpha
    if not (t_end > 0 and math.isfinite(t_end)):
        raise DriveInputError(f"t_end = {t_end}: expected a positive finite time")
    if not (h > 0 and math.isfinite(h)):
        raise DriveInputError(f"h = {h}: expected a positive finite step")
    output_every = int(output_every)
    if output_every < 1:
        raise DriveInputError(f"output_every = {output_every}: expected >= 1")
    if max_newton < 1:
        raise DriveInputError(f"max_newton = {max_newton}: expected >= 1")

    n_steps = max(1, math.ceil(t_end / h * (1.0 - 1e-12)))
    h = t_end / n_steps
    a1 = 1.0 + alpha

    M = np.asarray(system.M, dtype=float)
    B = np.asarray(system.B, dtype=float)
    K = np.asarray(system.K, dtype=float)
    n = M.shape[0]
    c = np.asarray(system.c, dtype=float).reshape(n)
    f_const = np.asarray(system.f_const, dtype=float).reshape(n)
    shape = np.asarray(system.load_shape, dtype=float).reshape(n)
    backlash = bool(system.backlash)
    k_G, u_G = float(system.k_G), float(system.u_G)

    y = np.array(system.y0 if y0 is None else y0, dtype=float).reshape(n)
    v = np.zeros(n) if yd0 is None else np.array(yd0, dtype=float).reshape(n)

    # the effective matrix of the contact regime, factored once
    c_a = 1.0 / (beta * h * h)  # a = c_a * Delta
    S0 = c_a * M + a1 * gamma / (beta * h) * B + a1 * K
    # Dense LU: measured per solve at n = 187, LAPACK getrs 8 us, a dense inverse product 7 us,
    # SuperLU (splu, 1900 non-zeros in L + U) 16 us, scipy.linalg.lu_solve 24 us (wrapper overhead).
    # Factor -S_0 / (1 + alpha): then w = -S_0^{-1} R_lin is one getrs on R_lin / (1 + alpha).
    with np.errstate(over="ignore", invalid="ignore"):
        lu, piv, info_lu = scipy.linalg.lapack.dgetrf(-S0 / a1)
    if info_lu != 0 or not np.all(np.isfinite(lu)):
        return _start_only(y, v, method, h, f"stopped at t = 0: the effective matrix of the step is singular or not "
                                            f"finite (getrf info = {info_lu}); check the masses and stiffnesses")

    def solve_neg(rhs: np.ndarray) -> np.ndarray:
        """-S_0^{-1} (1 + alpha) rhs."""
        return dgetrs(lu, piv, rhs)[0]

    # [K  B  f_c  s] @ [y_pred; v_pred; -1; -M(t_{n+1})] = K y_pred + B v_pred - f(t_{n+1}) in one product
    KBf = matvec_operator(np.hstack([K, B, f_const[:, None], shape[:, None]]))
    Mop, Bop, Kop = system.operators
    yv = np.empty(2 * n + 2)
    yv[2 * n] = -1.0

    t_grid = np.arange(n_steps + 1) * h
    torque = _torque_samples(system.torque, t_grid)

    def regime(d: float) -> int:
        return int(mesh_regime(d, u_G, SCALAR)) if backlash else CONTACT

    def mesh_force(d: float) -> float:
        return mesh_correction(d, k_G, u_G, SCALAR) if backlash else 0.0

    if backlash:
        p = solve_neg(c) * (-1.0 / a1)  # S_0^{-1} c
        s = float(c @ p)
        kappa = a1 * k_G * s
        q = a1 * s  # phi = delta + q * Delta F(delta) - zeta
        gap_slope = 1.0 - kappa
    thresholds = (0.0, -u_G)  # boundary between regime r and r + 1

    # start: a_0 from the equation of motion at t = 0; F_n = B v + K y + Delta F c - f(t_n)
    delta = float(c @ y)
    F = B @ v + K @ y + mesh_force(delta) * c - (f_const + shape * torque[0])
    try:
        a = np.linalg.solve(M, -F)
    except np.linalg.LinAlgError as e:
        return _start_only(y, v, method, h, f"stopped at t = 0: the mass matrix cannot be solved ({e})")
    r_now = regime(delta)

    # output buffers
    out_steps = list(range(0, n_steps + 1, output_every))
    if out_steps[-1] != n_steps:
        out_steps.append(n_steps)
    n_out = len(out_steps)
    T = np.empty(n_out)
    Y = np.empty((n, n_out))
    YD = np.empty((n, n_out))
    T[0], Y[:, 0], YD[:, 0] = 0.0, y, v
    energy = np.empty((3, n_out))  # E, P_in, P_d at the output samples

    def store_energy(i: int, k_step: int, d: float) -> None:
        with np.errstate(over="ignore", invalid="ignore"):
            U = float(mesh_correction_potential(d, k_G, u_G, SCALAR)) if backlash else 0.0
            energy[0, i] = 0.5 * float(v @ (Mop @ v)) + 0.5 * float(y @ (Kop @ y)) + U
            energy[1, i] = float((f_const + shape * torque[k_step]) @ v)
            energy[2, i] = float(v @ (Bop @ v))

    store_energy(0, 0, float(c @ y))
    i_out = 1
    next_out = out_steps[1] if n_out > 1 else -1

    events: list[MeshEvent] = []
    newton_total = 0
    complete, message = True, ""
    monitor, i_checked, energy_stop = EnergyMonitor(), 0, None
    # HHT's first step overshoots the energy of unresolved modes (x40 at omega h = 100, Hilber & Hughes
    # 1978) before dissipating it; the criterion is for the energy-conserving Newmark method
    check_energy = method == "newmark"
    h2 = h * h * (0.5 - beta)
    hg1 = h * (1.0 - gamma)
    hg = h * gamma
    k_done = 0

    for k in range(n_steps):
        y_pred = y + h * v + h2 * a
        v_pred = v + hg1 * a
        yv[:n] = y_pred
        yv[n:2 * n] = v_pred
        yv[2 * n + 1] = -torque[k + 1]
        R_lin = KBf @ yv  # R_lin / (1 + alpha)
        if alpha != 0.0:
            R_lin -= (alpha / a1) * F
        w = solve_neg(R_lin)

        if backlash:
            zeta = float(c @ y_pred) + float(c @ w)
            d, r, failed = delta, r_now, ""
            for _ in range(max_newton):
                newton_total += 1
                if r == CONTACT:
                    slope, dF = 1.0, 0.0
                elif r == GAP:
                    slope, dF = gap_slope, -k_G * d
                    if slope <= 0.0:
                        failed = (f"the gap tangent is singular or not monotone (kappa = {kappa:.3g} >= 1): "
                                  "the step is too large for the mesh stiffness")
                        break
                else:
                    slope, dF = 1.0, k_G * u_G
                phi = d + q * dF - zeta
                d_new = d - phi / slope
                r_new = regime(d_new)
                scale = max(abs(d_new), abs(zeta), abs(q * dF))
                if r_new == r and abs(d_new - d) <= tol * scale:
                    d = d_new
                    break
                d, r = d_new, r_new
            else:
                failed = f"the semi-smooth Newton iteration did not converge in {max_newton} iterations"
            if failed or not math.isfinite(d):
                complete = False
                message = f"stopped at t = {(k + 1) * h:.9g} s (step {k + 1}): {failed or 'non-finite delta'}"
                break
            dF = mesh_force(d)
            if dF != 0.0:
                w -= (a1 * dF) * p
        else:
            newton_total += 1
            d = 0.0

        y_new = y_pred + w
        a_new = c_a * w
        v_new = v_pred + hg * a_new
        if not (np.isfinite(y_new).all() and np.isfinite(v_new).all()):
            complete = False
            message = f"stopped at t = {(k + 1) * h:.9g} s (step {k + 1}): the state became non-finite (divergence)"
            break
        y, v, a = y_new, v_new, a_new
        if alpha != 0.0:
            # F_{n+1} from the discrete equation M a_{n+1} + (1 + alpha) F_{n+1} - alpha F_n = 0
            F = (alpha * F - Mop @ a) / a1

        if backlash:
            r_new = regime(d)
            if r_new != r_now:
                t0 = k * h
                step = 1 if r_new > r_now else -1
                for rr in range(r_now, r_new, step):
                    theta = thresholds[rr] if step > 0 else thresholds[rr - 1]
                    frac = (delta - theta) / (delta - d) if delta != d else 1.0
                    events.append(MeshEvent(time=t0 + h * min(max(frac, 0.0), 1.0), before=rr, after=rr + step))
            delta, r_now = d, r_new
        k_done = k + 1

        if k_done == next_out:
            T[i_out], Y[:, i_out], YD[:, i_out] = k_done * h, y, v
            store_energy(i_out, k_done, d)
            i_out += 1
            next_out = out_steps[i_out] if i_out < n_out else -1
            if check_energy and i_out - i_checked >= ENERGY_CHUNK:
                energy_stop = _energy_growth(monitor, T, energy, i_checked, i_out)
                i_checked = i_out
                if energy_stop is not None:
                    break

    if energy_stop is None and not complete and T[i_out - 1] != k_done * h:
        # a stopped run ends with its last good state, whether or not it was an output step
        T[i_out], Y[:, i_out], YD[:, i_out] = k_done * h, y, v
        store_energy(i_out, k_done, delta)
        i_out += 1
    if check_energy and energy_stop is None and i_checked < i_out:
        energy_stop = _energy_growth(monitor, T, energy, i_checked, i_out)
    if energy_stop is not None:  # keep the samples up to the first one that broke the energy criterion
        i_out, complete, message = energy_stop[0] + 1, False, energy_stop[1]
        events = [e for e in events if e.time <= T[i_out - 1]]
    return Trajectory(t=T[:i_out].copy(), y=Y[:, :i_out].copy(), yd=YD[:, :i_out].copy(), events=tuple(events),
                      solver=f"implicit-{method}",
                      info={"steps": k_done, "newton_iterations": newton_total, "factorizations": 1, "h": h},
                      complete=complete, message=message)
