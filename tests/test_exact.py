"""The exact propagator against closed forms, and its invariants on the full drive."""

import numpy as np
import pytest

from exudyn_drive.drive.excitation import ShortCircuitTorque
from exudyn_drive.drive.gear import BACK_FLANK, CONTACT, GAP, MeshEvent
from exudyn_drive.reference.exact import propagate_exact
from exudyn_drive.reference.run import build_system
from exudyn_drive.reference.system import PiecewiseLinearSystem

NO_TORQUE = ShortCircuitTorque(M_steady=0.0, M0=0.0, Omega=1.0, decay=0.0, phase=0.0)


def one_dof(m=2.0, k=8.0e3, b=0.0, u=1e-3, x0=2e-3, backlash=True, torque=NO_TORQUE, shape=0.0):
    return PiecewiseLinearSystem(M=np.array([[m]]), B=np.array([[b]]), K=np.array([[k]]), c=np.array([1.0]),
                                 k_G=k, b_G=0.0, u_G=u, f_const=np.zeros(1), load_shape=np.array([shape]),
                                 torque=torque, backlash=backlash, y0=np.array([x0]))


def test_one_dof_backlash_oscillator_matches_its_piecewise_closed_form():
    """Released from x0 > 0 at rest: contact quarter period, free flight over the gap, back-flank half
    period, flight back (closed form by hand: w = sqrt(k/m), v1 = x0 w, flight u / v1)."""
    m, k, u, x0 = 2.0, 8.0e3, 1e-3, 2e-3
    w = np.sqrt(k / m)
    tr = propagate_exact(one_dof(m, k, u=u, x0=x0), t_end=0.145, h=1e-3)  # coarse output: 1 ms
    t1 = np.pi / (2 * w)                 # contact -> gap at x = 0
    t2 = t1 + u / (x0 * w)               # gap -> back flank at x = -u
    t3 = t2 + np.pi / w                  # back flank -> gap at x = -u
    t4 = t3 + u / (x0 * w)               # gap -> contact at x = 0
    period = 2 * np.pi / w + 2 * u / (x0 * w)
    expect = [(t1, CONTACT, GAP), (t2, GAP, BACK_FLANK), (t3, BACK_FLANK, GAP), (t4, GAP, CONTACT),
              (t1 + period, CONTACT, GAP)]
    assert t1 + period < 0.145 < t2 + period and len(tr.events) == len(expect)
    for ev, (te, a, b) in zip(tr.events, expect):
        assert (ev.before, ev.after) == (a, b)
        assert ev.time == pytest.approx(te, abs=1e-13)
    # the motion in every phase: cosine in contact, straight flights at -+ v1, the back-flank half wave
    v1 = x0 * w
    t = tr.t
    x = np.where(t < t1, x0 * np.cos(w * t), 0.0)
    x = np.where((t >= t1) & (t < t2), -v1 * (t - t1), x)
    x = np.where((t >= t2) & (t < t3), -u - x0 * np.sin(w * (t - t2)), x)
    x = np.where((t >= t3) & (t < t4), -u + v1 * (t - t3), x)
    x = np.where((t >= t4) & (t < t1 + period), x0 * np.sin(w * (t - t4)), x)
    x = np.where(t >= t1 + period, -v1 * (t - t1 - period), x)
    np.testing.assert_allclose(tr.y[0], x, atol=1e-14)


def test_a_gap_shorter_than_the_output_step_is_still_found():
    # flight time u / (x0 w) = 1e-6 / (2e-3 * 63.2) = 7.9 us, output step 1 ms
    m, k, u, x0 = 2.0, 8.0e3, 1e-6, 2e-3
    w = np.sqrt(k / m)
    tr = propagate_exact(one_dof(m, k, u=u, x0=x0), t_end=0.1, h=1e-3)
    t1 = np.pi / (2 * w)
    assert [(e.before, e.after) for e in tr.events[:4]] == [(0, 1), (1, 2), (2, 1), (1, 0)]
    assert tr.events[1].time - tr.events[0].time == pytest.approx(u / (x0 * w), rel=1e-9)
    assert tr.events[0].time == pytest.approx(t1, abs=1e-13)


def test_forced_damped_oscillator_matches_the_closed_form():
    """m x'' + b x' + k x = -M0 exp(-a t) sin(Omega t - phi), x(0) = x0, x'(0) = 0, solved by hand with
    the complex particular solution X exp(sigma t), sigma = -a + i Omega, and the matching homogeneous part."""
    m, b, k = 3.0, 40.0, 5.0e4
    tq = ShortCircuitTorque(M_steady=1.0, M0=2.0, Omega=2 * np.pi * 90, decay=27.0, phase=0.3)
    x0 = 1e-4
    tr = propagate_exact(one_dof(m, k, b, x0=x0, backlash=False, torque=tq, shape=1.0), t_end=0.2, h=1e-4)
    sig = -tq.decay + 1j * tq.Omega
    Fhat = 1j * tq.M0 * np.exp(-1j * tq.phase)  # -M0 sin(theta) = Re(i M0 e^{i theta})
    X = Fhat / (m * sig**2 + b * sig + k)
    lam = np.roots([m, b, k])[0]  # complex pair
    # homogeneous A e^{lam t} + conj: 2 Re(A) = x0 - Re(X), 2 Re(A lam) = -Re(X sig)
    Mx = np.array([[1.0, 0.0], [lam.real, -lam.imag]])
    ar, ai = np.linalg.solve(2 * Mx, [x0 - X.real, -(X * sig).real])
    A = ar + 1j * ai
    t = tr.t
    x = (X * np.exp(sig * t)).real + 2 * (A * np.exp(lam * t)).real
    np.testing.assert_allclose(tr.y[0], x, atol=1e-13 * np.abs(x).max())


def test_linear_and_backlash_runs_coincide_until_the_first_opening(model):
    lin = propagate_exact(build_system(model, "linear"), 0.02, 1e-4)
    bl = propagate_exact(build_system(model, "backlash"), 0.02, 1e-4)
    t_open = bl.events[0].time
    before = lin.t < t_open
    scale = np.abs(lin.y[:, before]).max()
    assert np.abs(lin.y[:, before] - bl.y[:, before]).max() < 1e-12 * scale
    assert np.abs(lin.y[:, -1] - bl.y[:, -1]).max() > 1e-3 * scale


@pytest.mark.parametrize("event_step", [None, "output"], ids=["default event grid", "event grid = output grid"])
def test_output_step_does_not_change_the_solution(model, event_step):
    """10 kHz against 40 kHz output: with the default event grid (1.05e-4 s here) both search the same grid;
    with the event grid on the output grid the 40 kHz run searches one four times finer."""
    s = build_system(model, "backlash")
    a = propagate_exact(s, 0.03, 1e-4)
    b = propagate_exact(s, 0.03, 2.5e-5, event_step=2.5e-5 if event_step else None)
    assert b.info["event_grid_stride"] == (1 if event_step else 4)
    np.testing.assert_allclose(b.y[:, ::4], a.y, atol=1e-9 * np.abs(a.y).max())
    assert len(a.events) == len(b.events) > 2
    for ea, eb in zip(a.events, b.events):
        assert ea.time == pytest.approx(eb.time, abs=1e-12)


def test_output_finer_than_the_event_grid_equals_the_search_on_the_output_grid(model):
    """100 kHz output on the default event grid (8 output steps) against the event search on every output step
    (the propagator before the event grid was decoupled from the output): same regime changes, event times to
    1e-12 s, states to 1e-9 of their peaks (measured over the 0.2 s fault: 7.5e-16 s, 1.1e-13 (q),
    1.6e-10 (q'), which is the propagator's own rounding: q' is right to 2e-10 against extended precision)."""
    s = build_system(model, "backlash")
    fine = propagate_exact(s, 0.03, 1e-5, event_step=1e-5)
    grid = propagate_exact(s, 0.03, 1e-5)
    assert (fine.info["event_grid_stride"], grid.info["event_grid_stride"]) == (1, 8)
    assert [(e.before, e.after) for e in grid.events] == [(e.before, e.after) for e in fine.events]
    assert len(grid.events) > 2
    assert max(abs(a.time - b.time) for a, b in zip(grid.events, fine.events)) < 1e-12
    np.testing.assert_allclose(grid.y, fine.y, atol=1e-9 * np.abs(fine.y).max())
    np.testing.assert_allclose(grid.yd, fine.yd, atol=1e-9 * np.abs(fine.yd).max())


@pytest.mark.parametrize("modes", [40, 60])
def test_a_condensed_model_is_searched_on_the_grid_of_a_default_run(model, modes):
    """In condensed coordinates the mesh frequency sqrt(k_G c^T M^-1 c) lacks the mesh's local modes (211 rad/s at
    m = 40): the event grid it alone gave (6.4 ms at 10 kHz output) missed a contact loss of 1.9 ms and 8.7 um
    (found by a review). The default grid is no coarser than 1e-4 s: the 10 kHz run finds the 23 events of a
    search on every step of 40 kHz output, to 1e-13 s (measured 6e-15 s)."""
    s = build_system(model, "backlash", modes)
    a = propagate_exact(s, 0.2, 1e-4)
    b = propagate_exact(s, 0.2, 2.5e-5, event_step=2.5e-5)
    assert a.info["event_grid_step"] == pytest.approx(1e-4) and b.info["event_grid_stride"] == 1
    assert [(e.before, e.after) for e in a.events] == [(e.before, e.after) for e in b.events]
    assert len(a.events) > 10
    assert max(abs(x.time - y.time) for x, y in zip(a.events, b.events)) < 1e-13


def test_an_event_step_longer_than_the_default_leaves_the_default_grid(model):
    """event_step only refines: on m = 40 (where 1.7 / omega_mesh is 8 ms) event_step = 10 ms keeps the 1e-4 s grid
    that finds its 23 events, 100 kHz output keeps 8e-5 s on the full model."""
    from exudyn_drive.reference.exact import ExactPropagator

    assert ExactPropagator(build_system(model, "backlash", 40), 1e-4, event_step=1e-2).h == pytest.approx(1e-4)
    assert ExactPropagator(build_system(model, "backlash"), 1e-5, event_step=1e-2).h == pytest.approx(8e-5)


@pytest.mark.parametrize("t_end", [0.03003, 0.02997])
def test_a_run_ending_inside_an_event_grid_step(model, t_end):
    """t_end not on the event grid (3 and 5 output steps past its last point): the last output steps are
    checked and filled one by one; the run equals the same stretch of a longer run."""
    s = build_system(model, "backlash")
    tr = propagate_exact(s, t_end, 1e-5)
    long = propagate_exact(s, 0.031, 1e-5)
    n = int(round(t_end / 1e-5)) + 1
    assert tr.t.size == n and tr.complete and tr.info["event_grid_stride"] == 8
    np.testing.assert_allclose(tr.y, long.y[:, :n], atol=1e-12 * np.abs(long.y).max())
    np.testing.assert_allclose(tr.yd, long.yd[:, :n], atol=1e-10 * np.abs(long.yd).max())
    assert [e.time for e in tr.events] == pytest.approx([e.time for e in long.events if e.time <= t_end], abs=1e-15)


def test_energy_check_on_the_event_grid_stops_at_the_grid_point_after_the_growth(model):
    """A 100 kHz trajectory is checked at every 8th sample: an energy jump put in at sample 13 stops the run at
    sample 16, the first point of the event grid after it (the same resolution as a 12.5 kHz run)."""
    from exudyn_drive.reference.run import energy_check
    from exudyn_drive.reference.trajectory import Trajectory

    s = build_system(model, "backlash")
    tr = propagate_exact(s, 0.002, 1e-5)
    assert tr.info["event_grid_stride"] == 8
    yd = tr.yd.copy()
    yd[:, 13:] *= 1e4  # kinetic energy up 1e8-fold from sample 13 on
    bad = Trajectory(t=tr.t, y=tr.y, yd=yd, events=tr.events, solver="exact", info=tr.info, complete=True,
                     message="")
    out = energy_check(s, bad)
    assert not out.complete and out.t.size == 17 and out.info["stopped_at_sample"] == 16
    assert "t = 0.00016 s" in out.message
    assert energy_check(s, tr) is tr


def test_condensation_with_all_modes_reproduces_the_full_model(model):
    from exudyn_drive.analysis.condensation import master_modes
    full_sys = PiecewiseLinearSystem.from_model(model, "backlash")
    full = propagate_exact(full_sys, 0.03, 1e-4)
    cond_sys = full_sys.condensed(master_modes(model, 187))
    cond = propagate_exact(cond_sys, 0.03, 1e-4)
    np.testing.assert_allclose(cond_sys.full(cond.y), full.y, atol=1e-9 * np.abs(full.y).max())
    assert [(e.before, e.after) for e in cond.events] == [(e.before, e.after) for e in full.events]


def _energy_terms(s, tr):
    """Kinetic + potential energy and the running integrals of input work and dissipation."""
    from scipy.integrate import cumulative_simpson
    y, v, t = tr.y, tr.yd, tr.t
    Ek = 0.5 * np.einsum("it,ij,jt->t", v, s.M, v)
    Ep = 0.5 * np.einsum("it,ij,jt->t", y, s.K, y)
    d = s.c @ y
    k, u = s.k_G, s.u_G
    if s.backlash:
        Ep += np.where(d >= 0, 0.0, np.where(d >= -u, -0.5 * k * d**2, -0.5 * k * u**2 + k * u * (d + u)))
    f = s.rhs_load(t)
    power_in = np.einsum("it,it->t", f, v)
    power_diss = np.einsum("it,ij,jt->t", v, s.B, v)
    W = cumulative_simpson(power_in, x=t, initial=0.0)
    D = cumulative_simpson(power_diss, x=t, initial=0.0)
    return Ek + Ep, W, D


@pytest.mark.parametrize("mesh", ["linear", "backlash"])
def test_energy_balance_of_a_run(model, mesh):
    """E(t) - E(0) = input work - dissipated energy, to 1e-6 of the energy turned over."""
    s = build_system(model, mesh, modes=60)  # condensed: the fine quadrature grid stays affordable
    tr = propagate_exact(s, 0.05, 2e-6)
    E, W, D = _energy_terms(s, tr)
    residual = (E - E[0]) - (W - D)
    scale = max(np.abs(W).max(), np.abs(D).max())
    assert np.abs(residual).max() < 1e-6 * scale


# ---- the fast paths against independent routes ----

def three_dof(u=1e-4, M0=150.0, stiff_mode=False):
    """Three masses in a grounded chain (non-proportional damping), the mesh between masses 2 and 3,
    a torque on mass 1: hand-made data with contact losses and back-flank contacts in 0.2 s.
    stiff_mode adds a fourth mass of 0.01 kg on mass 1 with k = 1e8 N/m (1e5 rad/s): a large |A|, so
    base levels above 0, while the events stay slow."""
    M = np.diag([2.0, 1.0, 3.0])
    K = np.array([[9e4, -4e4, 0.0], [-4e4, 7e4, -3e4], [0.0, -3e4, 5e4]])
    f = np.array([0.0, 40.0, -40.0])
    c, shape = np.array([0.0, 1.0, -1.0]), np.array([1.0, 0.0, 0.0])
    B = 1e-4 * K + np.array([[3.0, 0, 0], [0, 0, 0], [0, 0, 1.0]])
    if stiff_mode:
        M, K, B = (np.pad(X, (0, 1)) for X in (M, K, B))
        M[3, 3], k4 = 0.01, 1e8
        K[np.ix_([0, 3], [0, 3])] += k4 * np.array([[1.0, -1.0], [-1.0, 1.0]])
        B[np.ix_([0, 3], [0, 3])] += 1e-6 * k4 * np.array([[1.0, -1.0], [-1.0, 1.0]])
        f, c, shape = (np.append(x, 0.0) for x in (f, c, shape))
    tq = ShortCircuitTorque(M_steady=0.0, M0=M0, Omega=2 * np.pi * 40, decay=10.0, phase=0.0)
    y0 = np.linalg.solve(K, f)  # static, in contact (c y0 > 0)
    return PiecewiseLinearSystem(M=M, B=B, K=K, c=c, k_G=3e4, b_G=0.0, u_G=u, f_const=f,
                                 load_shape=shape, torque=tq, backlash=True, y0=y0)


def brute_force(s, t_end, h, sub=64):
    """Independent route: physical first-order form X = [y, y', z, 1], scipy expm on steps of h / sub,
    each sign change of delta - threshold refined by brentq on c^T expm(A_r tau) X, and every output
    sample by expm from the state at the last event."""
    from scipy.linalg import expm
    from scipy.optimize import brentq

    n, Minv = s.n, np.linalg.inv(s.M)
    a, Om, ph = s.torque.decay, s.torque.Omega, s.torque.phase

    def A_of(r):
        K_r, f_r = s.regime_matrices(r)
        A = np.zeros((2 * n + 3, 2 * n + 3))
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n, :n] = -Minv @ K_r
        A[n:2 * n, n:2 * n] = -Minv @ s.B
        A[n:2 * n, 2 * n] = -s.torque.M0 * Minv @ s.load_shape
        A[n:2 * n, 2 * n + 2] = Minv @ f_r
        A[2 * n:2 * n + 2, 2 * n:2 * n + 2] = [[-a, Om], [-Om, -a]]
        return A

    As = {r: A_of(r) for r in (CONTACT, GAP, BACK_FLANK)}
    steps = {r: expm(A * (h / sub)) for r, A in As.items()}
    leave = {CONTACT: [(0.0, GAP)], GAP: [(0.0, CONTACT), (-s.u_G, BACK_FLANK)], BACK_FLANK: [(-s.u_G, GAP)]}
    X = np.concatenate([s.y0, np.zeros(n), [np.sin(-ph), np.cos(-ph), 1.0]])
    r, t, t_seg, X_seg, events = s.regime_of(float(s.c @ s.y0)), 0.0, 0.0, X.copy(), []
    grid = np.arange(int(round(t_end / h)) + 1) * h
    out, k = np.empty((2 * n, grid.size)), 0

    def sample_until(t_last):
        nonlocal k
        while k < grid.size and grid[k] <= t_last + 1e-15:
            out[:, k] = (expm(As[r] * (grid[k] - t_seg)) @ X_seg)[:2 * n]
            k += 1

    for i in range(int(round(t_end / h)) * sub):
        t1 = (i + 1) * h / sub
        X1 = steps[r] @ X if t == i * h / sub else expm(As[r] * (t1 - t)) @ X
        hits = []
        for thr, r1 in leave[r]:
            g0, g1 = s.c @ X[:n] - thr, s.c @ X1[:n] - thr
            if g0 * g1 < 0:
                tau = brentq(lambda x: s.c @ (expm(As[r] * x) @ X)[:n] - thr, 0.0, t1 - t, xtol=1e-18, rtol=1e-15)
                hits.append((tau, r1))
        if hits:
            tau, r1 = min(hits)
            sample_until(t + tau)
            t_seg = t + tau
            X_seg = expm(As[r] * tau) @ X
            events.append(MeshEvent(t_seg, r, r1))
            r = r1
            X1 = expm(As[r] * (t1 - t_seg)) @ X_seg  # the rest of the step in the new regime
        sample_until(t1)
        X, t = X1, t1
    return grid, out[:n], out[n:], events


@pytest.mark.parametrize("stiff_mode", [False, True])
@pytest.mark.parametrize("event_step", [None, 8e-3], ids=["event grid = output grid", "event grid 8 output steps"])
def test_three_dof_backlash_run_matches_an_independent_event_propagator(stiff_mode, event_step, monkeypatch):
    """Event times to 1e-13 s and states to 1e-11 of their peaks against `brute_force` (scipy expm and
    brentq, no dyadic levels, no windows, no polynomials), with every kind of regime change, several
    per output step; the stiff mode puts the base level above 0 (descent by rows, then the leaf) and lets an
    event grid of 8 output steps be (the marked ones checked output step by output step)."""
    from exudyn_drive.reference import exact
    from exudyn_drive.reference.exact import ExactPropagator

    monkeypatch.setattr(exact, "DEFAULT_EVENT_STEP", 1.0)  # the bound of the default grid, for a system in ms
    s = three_dof(stiff_mode=stiff_mode)
    P = ExactPropagator(s, 1e-3, event_step or 1e-3)
    assert (P.base > 3) == stiff_mode
    assert P.fine == (3 if stiff_mode and event_step else 0)
    tr = propagate_exact(s, 0.2, 1e-3, event_step=event_step or 1e-3)
    t, y, yd, events = brute_force(s, 0.2, 1e-3)
    kinds = {(e.before, e.after) for e in events}
    assert {(0, 1), (1, 2), (2, 1), (1, 0)} <= kinds and len(events) >= 20
    assert [(e.before, e.after) for e in tr.events] == [(e.before, e.after) for e in events]
    assert max(abs(a.time - b.time) for a, b in zip(tr.events, events)) < 1e-13
    # measured: 8e-14 (no stiff mode) and 2e-12 (stiff mode: expm of the badly scaled physical-coordinate A)
    np.testing.assert_allclose(tr.y, y, atol=1e-11 * np.abs(y).max())
    np.testing.assert_allclose(tr.yd, yd, atol=1e-11 * np.abs(yd).max())


@pytest.mark.parametrize("h", [1e-3, 2.5e-4, 1e-4])
def test_three_dof_event_times_do_not_depend_on_the_output_step(h):
    """The event grid (the output grid: all steps here are 1e-4 s or longer), the base level and the windows change
    with h; the events must not (against a run at 2 ms, an output step none of the cases uses)."""
    s = three_dof(stiff_mode=True)
    ref = propagate_exact(s, 0.2, 2e-3)
    tr = propagate_exact(s, 0.2, h)
    assert [(e.before, e.after) for e in tr.events] == [(e.before, e.after) for e in ref.events]
    assert max(abs(a.time - b.time) for a, b in zip(tr.events, ref.events)) < 1e-12
    every = int(round(2e-3 / h))
    np.testing.assert_allclose(tr.y[:, ::every], ref.y, atol=1e-10 * np.abs(ref.y).max())


def test_transition_levels_equal_expm_of_the_step(model):
    """Squared-up levels against scipy's expm of A h / 2^l itself (its own scaling), full drive."""
    from scipy.linalg import expm

    from exudyn_drive.reference.exact import ExactPropagator

    p = ExactPropagator(build_system(model, "backlash"), 1e-4)
    for r in (CONTACT, GAP):
        F = p.flow(r)
        for level in (-2, 0, F.base // 2, F.base):
            E = expm(F.A * (1e-4 / 2.0**level))
            assert np.abs(F.matrix(level) - E).max() < 1e-12 * max(1.0, np.abs(E).max())


def test_switch_inside_a_base_interval_equals_two_matrix_exponentials():
    """The leaf's correction (state and new delta polynomial after a regime change at s_e inside the
    base interval) against expm(A_new (1 - s_e) tau) expm(A_old s_e tau) Z, for every kind of change."""
    from scipy.linalg import expm

    from exudyn_drive.reference.exact import ExactPropagator
    from exudyn_drive.reference.leaf import Piece

    s = three_dof()
    p = ExactPropagator(s, 1e-3)
    rng = np.random.default_rng(3)
    Z0 = p.initial_state(s.y0, np.zeros(3))
    for r0, r1 in [(CONTACT, GAP), (GAP, CONTACT), (GAP, BACK_FLANK), (BACK_FLANK, GAP)]:
        Z = Z0.copy()
        Z[:2 * s.n] *= 1 + 0.3 * rng.standard_normal(2 * s.n)
        Z[-1] = p._flag(r0)
        F0, F1, tau, s_e = p.flow(r0), p.flow(r1), p.h / 2.0**p.base, 0.37
        leaf = p.leaf
        leaf.piece, leaf.corr, leaf.flows, leaf.b_of = Piece(F0.T @ Z, 0.0, r0), np.zeros_like(Z), p.flow, p._flag
        leaf._switch(s_e, r1)
        Ze = expm(F0.A * (s_e * tau)) @ Z
        Ze[-1] = p._flag(r1)
        expect = expm(F1.A * ((1 - s_e) * tau)) @ Ze
        got = F0.matrix(p.base) @ Z + leaf.corr
        assert np.abs(got - expect).max() < 1e-13 * np.abs(expect).max()
        for x in (0.0, 0.2, 0.63):
            d_expect = p.ell @ expm(F1.A * (x * tau)) @ Ze
            d_got = leaf.piece.delta(np.array([s_e + x]))[0][0]
            assert abs(d_got - d_expect) < 1e-13 * np.abs(p.ell @ Ze) + 1e-25


def _leaf(K=43, u=1e-4):
    from exudyn_drive.reference.leaf import LeafSolver
    from exudyn_drive.reference.transition import beta_table

    return LeafSolver(K, beta_table(K), None, None, u, 4, 20)


def _taylor_like(rng, K, norm=6.0):
    """Coefficients of the size of a base interval's Taylor series: norm^k / k! (random signs)."""
    from math import factorial

    return rng.standard_normal(K) * np.array([norm**k / factorial(k) for k in range(K)]) * 1e-4


def test_the_leafs_taylor_shift_is_the_polynomial_re_expanded():
    """shift(c, a, L): the coefficients b of p(a + L y) in y (the vector form and the matrix form, for an origin
    near 0), checked by evaluating both sides at points (numpy's polyval on the unshifted p)."""
    rng = np.random.default_rng(5)
    leaf = _leaf()
    for a, L in [(0.0, 1.0), (0.0, 1 / 64), (0.3, 1.0), (0.3, 1 / 64), (-0.02, 1 / 4096), (0.999, 1 / 16),
                 (1e-9, 1 / 64), (3e-7, 1.0)]:  # the last two: the matrix form (a power of 1 / a out of range)
        c = _taylor_like(rng, leaf.K)
        b = leaf.shift(c, a, L)
        y = np.linspace(0.0, 1.0, 11)
        expect = np.polynomial.polynomial.polyval(a + L * y, c)
        got = np.polynomial.polynomial.polyval(y, b)
        scale = np.polynomial.polynomial.polyval(np.abs(a) + L * y, np.abs(c)).max()
        assert np.abs(got - expect).max() < 1e-14 * scale, (a, L)


@pytest.mark.parametrize("norm", [6.0, 8.0], ids=["|A tau| 6 (the drive)", "|A tau| 8 (the bound)"])
@pytest.mark.parametrize("regime", [CONTACT, GAP, BACK_FLANK])
def test_the_leafs_block_values_and_marks_equal_the_direct_evaluation(regime, norm):
    """One product of the block's grid matrix (`leaf._grid`) against delta and its rate from the powers of
    s - origin (`Piece.delta`) and the marks of `hermite.marked` on them, for blocks of 16 and 64 intervals at
    three levels, from interval i on, with the piece's origin at 0 or inside interval i - 1 (a new piece after a
    regime change: the leaf evaluates a piece from its origin on)."""
    from exudyn_drive.reference.hermite import marked
    from exudyn_drive.reference.leaf import Piece

    rng = np.random.default_rng(11)
    u = 1e-4
    leaf = _leaf(u=u)
    offset = {CONTACT: 0.0, GAP: -0.5 * u, BACK_FLANK: -1.5 * u}[regime]
    seen = 0
    for trial in range(300):
        n = (16, 64)[trial % 2]
        length = 2.0 ** -(6 * (trial % 3) + int(np.log2(n)))
        s0 = length * n * rng.integers(0, 2**(6 * (trial % 3))) if trial % 3 else 0.0
        i = int(rng.integers(0, n))
        s_i = s0 + i * length
        origin = 0.0 if trial % 4 < 2 or i == 0 else s_i - rng.uniform(0, length)
        c = _taylor_like(rng, leaf.K, norm)
        c[0] += offset  # delta near the regime: some intervals marked, some not
        piece = Piece(c, origin, regime)
        d, v, marks = leaf._evaluate(piece, s0, n, length, i)
        d_ref, v_ref = piece.delta(s0 + np.arange(i, n + 1) * length)
        v_ref = v_ref * length
        # the shifted polynomial rounds like a sum of K terms |c_k| (s_i - origin + L)^k: about K eps of it
        reach = s_i - origin + n * length
        scale_d = np.polynomial.polynomial.polyval(reach, np.abs(c))
        scale_v = np.polynomial.polynomial.polyval(reach, np.abs(c[1:]) * np.arange(1, leaf.K)) * length
        assert np.abs(d - d_ref).max() < 5e-14 * scale_d and np.abs(v - v_ref).max() < 5e-14 * scale_v
        assert marks == [j + i for j in np.flatnonzero(marked(regime, d_ref, v_ref, u))]
        seen += bool(marks)
    assert 20 < seen < 280  # both outcomes tested


@pytest.mark.parametrize("regime, side", [(CONTACT, "below 0"), (GAP, "above 0"), (GAP, "below -u"),
                                          (BACK_FLANK, "above -u")])
def test_the_leaf_marks_an_excursion_that_only_the_hermite_samples_see(regime, side):
    """delta inside the regime at every point of the block, but out of it in the middle of interval j: the
    interval is marked through the Hermite samples (a quadratic: its Hermite interpolant is itself), not by
    the shortcut that finds nothing marked."""
    from exudyn_drive.reference.leaf import Piece

    u, n, length, j = 1e-4, 64, 1 / 64, 37
    leaf = _leaf(u=u)
    mid, w = (j + 0.5) * length, 0.3 * length  # the excursion: |s - mid| < w (inside the interval)
    level, sign = {"below 0": (0.0, 1.0), "above 0": (0.0, -1.0), "below -u": (-u, 1.0), "above -u": (-u, -1.0)}[side]
    # delta = level + sign A ((s - mid)^2 - w^2), |A (s - mid)^2| <= u / 4 on the block: at the points
    # (|s - mid| >= length / 2 > w) inside the regime, out of it for |s - mid| < w
    A = 0.25 * u
    c = np.zeros(leaf.K)
    c[0], c[1], c[2] = level + sign * A * (mid**2 - w**2), -2 * sign * A * mid, sign * A
    d, v, marks = leaf._evaluate(Piece(c, 0.0, regime), 0.0, n, length, 0)
    assert np.all(regime_of_each(d[1:], u) == regime)
    assert marks == [j]


def regime_of_each(d, u):
    return np.where(d >= 0, CONTACT, np.where(d >= -u, GAP, BACK_FLANK))


@pytest.mark.parametrize("modes", [None, 120], ids=["full (sparse products)", "m = 120 (dense)"])
def test_the_energy_terms_equal_the_quadratic_forms(model, modes):
    """`energy_terms` (the energy check's E, P_in, P_d; CSR products for the sparse full matrices) against
    the quadratic forms written out with dense matrices (the test's own einsum)."""
    s = build_system(model, "backlash", modes)
    tr = propagate_exact(s, 0.02, 1e-4)
    E, P_in, P_d = s.energy_terms(tr.t, tr.y, tr.yd)
    y, v = tr.y, tr.yd
    d = s.c @ y
    k, u = s.k_G, s.u_G
    E_ref = 0.5 * np.einsum("it,ij,jt->t", v, s.M, v) + 0.5 * np.einsum("it,ij,jt->t", y, s.K, y) + \
        np.where(d >= 0, 0.0, np.where(d >= -u, -0.5 * k * d**2, -0.5 * k * u**2 + k * u * (d + u)))
    np.testing.assert_allclose(E, E_ref, rtol=1e-12, atol=1e-12 * np.abs(E_ref).max())
    np.testing.assert_allclose(P_in, np.einsum("it,it->t", s.rhs_load(tr.t), v), rtol=1e-10,
                               atol=1e-12 * np.abs(P_in).max())
    np.testing.assert_allclose(P_d, np.einsum("it,ij,jt->t", v, s.B, v), rtol=1e-10, atol=1e-12 * np.abs(P_d).max())


@pytest.mark.parametrize("h", [1e-4, 1e-5], ids=["10 kHz", "100 kHz"])
def test_threads_give_the_run_of_one_thread_bit_for_bit(model, monkeypatch, h):
    """The regime flows built at once in two threads, and the fill's main pass in two halves (the first pass at
    10 kHz, the second at 100 kHz): each thread computes what the one thread did, on disjoint data; any race would
    show as a difference (or as a non-deterministic one)."""
    from exudyn_drive import cache
    from exudyn_drive.reference import exact

    s = build_system(model, "backlash")
    runs = []
    for threads in (1, 2, 2):
        monkeypatch.setattr(exact, "THREADS", threads)
        with cache.disabled():
            runs.append(propagate_exact(s, 0.03, h))
    for tr in runs[1:]:
        assert np.array_equal(tr.y, runs[0].y) and np.array_equal(tr.yd, runs[0].yd)
        assert tr.events == runs[0].events and len(tr.events) > 2


def test_the_fill_by_stacked_powers_equals_the_step_by_step_chain(model, monkeypatch):
    """100 kHz output (8 output steps per event-grid step): the 7 output points after each grid point formed from it by
    the powers P, P^2, .. P^STACK at once, against STACK = 1 (each point from the one before, as the fill did before):
    equal to rounding, q to 1e-13 and q' to 1e-11 of their peaks (measured 6e-15 and 1.7e-12)."""
    from exudyn_drive import cache
    from exudyn_drive.reference import exact

    s = build_system(model, "backlash")
    runs = {}
    for stack in (1, 3, 7):
        monkeypatch.setattr(exact, "STACK", stack)
        with cache.disabled():
            runs[stack] = propagate_exact(s, 0.03, 1e-5)
    for stack in (3, 7):
        assert runs[stack].events == runs[1].events  # the stepping does not depend on the fill
        np.testing.assert_allclose(runs[stack].y, runs[1].y, rtol=0, atol=1e-13 * np.abs(runs[1].y).max())
        np.testing.assert_allclose(runs[stack].yd, runs[1].yd, rtol=0, atol=1e-11 * np.abs(runs[1].yd).max())


def test_a_callers_error_state_holds_in_the_threads(monkeypatch):
    """A diverging run whose caller silences overflow (np.errstate) warns of nothing, also from the threads that
    build the flows and fill the output (they run in a copy of the caller's context), with warnings as errors."""
    import warnings

    from exudyn_drive.reference import exact

    monkeypatch.setattr(exact, "DEFAULT_EVENT_STEP", 1.0)
    monkeypatch.setattr(exact, "THREADS", 2)
    monkeypatch.setattr(exact, "THREADS_MIN_STATE", 0)  # threads for this 2-DOF system too
    s = PiecewiseLinearSystem(M=np.diag([1.0, 0.01]), B=np.diag([-25.0, -2 * 0.01 * 0.01 * 1e5]),
                              K=np.diag([4e4, 1e8]), c=np.array([1.0, 0.0]), k_G=4e4, b_G=0.0, u_G=1.0,
                              f_const=np.zeros(2), load_shape=np.zeros(2), backlash=True, y0=np.array([-8.2e-10, 1e-3]),
                              torque=NO_TORQUE)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="ignore", invalid="ignore"):
            tr = propagate_exact(s, 1.5, 1e-4, yd0=np.array([1.14e-7, 0.0]))
    assert tr.info["event_grid_stride"] > 1 and not tr.complete and tr.message.startswith("diverged")


def test_the_thread_count_comes_from_the_environment_and_sweep_workers_get_one(monkeypatch):
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.reference import exact
    from exudyn_drive.studies.executors import single_threaded_children

    monkeypatch.setattr(exact, "THREADS", None)
    monkeypatch.delenv("EXUDYN_DRIVE_THREADS", raising=False)
    assert exact.thread_count() == 2
    with single_threaded_children():  # what a sweep's worker processes start with
        assert exact.thread_count() == 1
    for bad in ("0", "two", "-1", "", "\u00b2"):  # (a superscript two passes str.isdigit, found by a review)
        monkeypatch.setenv("EXUDYN_DRIVE_THREADS", bad)
        with pytest.raises(DriveInputError, match="EXUDYN_DRIVE_THREADS = .*expected a whole number of threads"):
            exact.thread_count()
    # refused also by a run of a system below THREADS_MIN_STATE, which does not use the threads
    with pytest.raises(DriveInputError, match="EXUDYN_DRIVE_THREADS"):
        propagate_exact(one_dof(), t_end=0.01, h=1e-3)
    monkeypatch.delenv("EXUDYN_DRIVE_THREADS")
    for bad in (0, -2, 1.5):
        monkeypatch.setattr(exact, "THREADS", bad)
        with pytest.raises(DriveInputError, match="THREADS = .*expected a whole number of threads"):
            exact.thread_count()
