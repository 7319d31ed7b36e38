"""The exact propagator against closed forms, and its invariants on the full drive."""
from dataclasses import replace

import numpy as np
import pytest

from exudyn_drive.drive.excitation import ShortCircuitTorque
from exudyn_drive.drive.gear import BACK_FLANK, CONTACT, GAP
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
    tr = propagate_exact(one_dof(m, k, u=u, x0=x0), t_end=0.12, h=1e-3)  # coarse output: 1 ms
    t1 = np.pi / (2 * w)                 # contact -> gap at x = 0
    t2 = t1 + u / (x0 * w)               # gap -> back flank at x = -u
    t3 = t2 + np.pi / w                  # back flank -> gap at x = -u
    t4 = t3 + u / (x0 * w)               # gap -> contact at x = 0
    period = 2 * np.pi / w + 2 * u / (x0 * w)
    expect = [(t1, CONTACT, GAP), (t2, GAP, BACK_FLANK), (t3, BACK_FLANK, GAP), (t4, GAP, CONTACT),
              (t1 + period, CONTACT, GAP)]
    for ev, (te, a, b) in zip(tr.events, expect):
        assert (ev.before, ev.after) == (a, b)
        assert ev.time == pytest.approx(te, abs=1e-13)
    # amplitude on the back flank: -u - x0, at the middle of the back-flank phase
    x_bf = -u - x0 * np.sin(w * (tr.t - t2))
    sel = (tr.t > t2) & (tr.t < t3)
    np.testing.assert_allclose(tr.y[0, sel], x_bf[sel], atol=1e-14)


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


def test_output_step_does_not_change_the_solution(model):
    s = build_system(model, "backlash")
    a = propagate_exact(s, 0.03, 1e-4)
    b = propagate_exact(s, 0.03, 2.5e-5)
    np.testing.assert_allclose(b.y[:, ::4], a.y, atol=1e-9 * np.abs(a.y).max())
    assert len(a.events) == len(b.events) > 2
    for ea, eb in zip(a.events, b.events):
        assert ea.time == pytest.approx(eb.time, abs=1e-12)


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
