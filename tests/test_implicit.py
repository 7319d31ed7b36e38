"""Implicit Newmark / HHT-alpha integration of the piecewise linear drive equations.

Every reference value is a closed form (its provenance is given where it is used); the full
drive is only checked for its observed order, against itself.
"""
from dataclasses import dataclass, fields, replace

import numpy as np
import pytest

from exudyn_drive.drive.excitation import ShortCircuitTorque
from exudyn_drive.drive.gear import BACK_FLANK, CONTACT, GAP
from exudyn_drive.reference.implicit import integrate_implicit
from exudyn_drive.reference.system import PiecewiseLinearSystem

METHODS = [("newmark", 0.0), ("hht", -0.05), ("hht", -1.0 / 3.0)]


@dataclass(frozen=True)
class ZeroTorque:
    def __call__(self, t):
        return 0.0


def oscillator(m, b, k, F0=0.0, F=0.0, Omega=1.0, x0=0.0, backlash=False, u_G=0.0):
    """m x'' + b x' + k x + Delta F(x) = F0 + F sin(Omega t), with k_G = k (mesh spring = the spring)."""
    # ShortCircuitTorque with M_steady = 0, M0 = 1, decay = 0, phase = pi: M(t) = -sin(Omega t - pi) = sin(Omega t)
    torque = ShortCircuitTorque(M_steady=0.0, M0=1.0, Omega=Omega, decay=0.0, phase=np.pi) if F else ZeroTorque()
    values = dict(M=np.array([[m]]), B=np.array([[b]]), K=np.array([[k]]), c=np.array([1.0]), k_G=k, b_G=0.0,
                  u_G=u_G, f_const=np.array([F0]), load_shape=np.array([F]), torque=torque, backlash=backlash,
                  y0=np.array([x0]), f_static=np.array([F0]), rigid_mode=np.zeros(1), basis=None)
    return PiecewiseLinearSystem(**{f.name: values[f.name] for f in fields(PiecewiseLinearSystem)})


def observed_order(hs, errors):
    return np.polyfit(np.log(hs), np.log(errors), 1)[0]


# ---------------------------------------------------------------- linear one-DOF oscillator
M1, B1, K1 = 2.0, 4.0, 800.0
W1 = np.sqrt(K1 / M1)  # 20 rad/s
Z1 = B1 / (2.0 * np.sqrt(K1 * M1))  # 0.05
WD1 = W1 * np.sqrt(1.0 - Z1 ** 2)
F0_STEP = 3.0
F_HARM, OMEGA_HARM = 5.0, 13.0


def x_step(t):
    """Step response from rest (any vibration text, e.g. Inman, Engineering Vibration, sect. 3.2):
    x = F0/k [1 - exp(-zeta w t) (cos w_d t + zeta w / w_d sin w_d t)]."""
    return F0_STEP / K1 * (1.0 - np.exp(-Z1 * W1 * t) * (np.cos(WD1 * t) + Z1 * W1 / WD1 * np.sin(WD1 * t)))


def x_harmonic(t):
    """F sin(Omega t) from rest: the steady part Im(F e^{i Omega t} / (k - m Omega^2 + i b Omega)) plus the
    free damped vibration exp(-zeta w t)(C1 cos w_d t + C2 sin w_d t) with C1, C2 from x(0) = x'(0) = 0."""
    X = F_HARM / (K1 - M1 * OMEGA_HARM ** 2 + 1j * B1 * OMEGA_HARM)
    xp, xp0, xpd0 = np.imag(X * np.exp(1j * OMEGA_HARM * t)), np.imag(X), np.real(X) * OMEGA_HARM
    C1 = -xp0
    C2 = (Z1 * W1 * C1 - xpd0) / WD1
    return xp + np.exp(-Z1 * W1 * t) * (C1 * np.cos(WD1 * t) + C2 * np.sin(WD1 * t))


@pytest.mark.parametrize("method,alpha", METHODS)
@pytest.mark.parametrize("case", ["step", "harmonic"])
def test_linear_oscillator_second_order(case, method, alpha):
    if case == "step":
        system, exact, scale = oscillator(M1, B1, K1, F0=F0_STEP), x_step, F0_STEP / K1
    else:
        system, exact, scale = oscillator(M1, B1, K1, F=F_HARM, Omega=OMEGA_HARM), x_harmonic, F_HARM / K1
    hs = [0.01, 0.005, 0.0025]  # w h = 0.2 ... 0.05, over 2 s (6 periods)
    errors = []
    for h in hs:
        tr = integrate_implicit(system, 2.0, h, method=method, alpha=alpha)
        assert tr.complete and tr.solver == f"implicit-{method}"
        np.testing.assert_allclose(tr.t, np.arange(len(tr.t)) * h, atol=1e-12)
        errors.append(np.abs(tr.y[0] - exact(tr.t)).max())
    order = observed_order(hs, errors)
    assert 1.8 <= order <= 2.2, (errors, order)
    assert errors[-1] < 0.01 * scale


def test_newmark_keeps_energy_and_hht_dissipates_unresolved_modes():
    # undamped, w h = 100: Newmark (trapezoidal rule) has spectral radius 1 for every w h, so the
    # energy m v^2/2 + k x^2/2 is an exact invariant; HHT has rho_inf = (1 + alpha)/(1 - alpha) = 1/2
    # at alpha = -1/3 (Hilber, Hughes, Taylor 1977), so the energy falls like ~(1/4)^steps -- after the
    # first step, which overshoots in velocity by ~ omega h for a start from a displacement (Hilber & Hughes
    # 1978; by hand for w h = 100: v_1 = w h ((1 - gamma) a_0 + gamma a_1) = -6.28 w x_0, E_1 = 39.9 E_0).
    m, k = 1.0, 1.0e6
    system = oscillator(m, 0.0, k, x0=1e-3)
    n_steps = 40
    E0 = 0.5 * k * 1e-6
    tr = integrate_implicit(system, n_steps * 0.1, 0.1, method="newmark")
    E = 0.5 * m * tr.yd[0] ** 2 + 0.5 * k * tr.y[0] ** 2
    np.testing.assert_allclose(E, E0, rtol=1e-10)
    tr = integrate_implicit(system, n_steps * 0.1, 0.1, method="hht", alpha=-1.0 / 3.0)
    E = 0.5 * m * tr.yd[0] ** 2 + 0.5 * k * tr.y[0] ** 2
    assert E[1] == pytest.approx(39.93 * E0, rel=1e-3)
    assert np.all(np.diff(E[1:]) <= 0.0) and E[-1] < 1e-15 * E0


# ---------------------------------------------------------------- one-DOF oscillator with backlash
MB, WB = 1.0, 2.0 * np.pi  # contact period 1 s
KB = MB * WB ** 2
X0, UG = 1.0, 0.5
T1 = np.pi / (2.0 * WB)  # x0 cos(w t) reaches x = 0
T_GAP = UG / (X0 * WB)  # free flight across the gap at |v1| = x0 w
T_BACK = np.pi / WB  # half period of x + u_G on the back flank
PERIOD = 2.0 * np.pi / WB + 2.0 * UG / (X0 * WB)


def backlash_events(t_end):
    """Closed form: contact until T1, gap for T_GAP, back flank for T_BACK, gap for T_GAP, contact for
    half a period (3 quarters of the cycle in contact with the first quarter), period PERIOD."""
    cycle = [(T1, CONTACT, GAP), (T1 + T_GAP, GAP, BACK_FLANK), (T1 + T_GAP + T_BACK, BACK_FLANK, GAP),
             (T1 + 2 * T_GAP + T_BACK, GAP, CONTACT)]
    events, base = [], 0.0
    while base + T1 <= t_end:
        events += [(base + t, a, b) for t, a, b in cycle if base + t <= t_end]
        base += PERIOD
    return events


def x_backlash(t):
    """The piecewise closed form of the periodic motion (see backlash_events)."""
    tau = np.mod(t, PERIOD)
    b1, b2, b3, b4 = T1, T1 + T_GAP, T1 + T_GAP + T_BACK, T1 + 2 * T_GAP + T_BACK
    return np.select([tau < b1, tau < b2, tau < b3, tau < b4],
                     [X0 * np.cos(WB * tau), -X0 * WB * (tau - b1), -UG - X0 * np.sin(WB * (tau - b2)),
                      -UG + X0 * WB * (tau - b3)],
                     X0 * np.sin(WB * (tau - b4)))


def backlash_energy(x, v):
    """m v^2/2 + potential of k x + Delta F(x): k x^2/2 in contact, 0 in the gap, k (x + u_G)^2/2 on the back flank."""
    V = np.where(x >= 0, 0.5 * KB * x ** 2, np.where(x >= -UG, 0.0, 0.5 * KB * (x + UG) ** 2))
    return 0.5 * MB * v ** 2 + V


@pytest.mark.parametrize("method,alpha", [("newmark", 0.0), ("hht", -0.1)])
def test_backlash_oscillator_closed_form(method, alpha):
    system = oscillator(MB, 0.0, KB, x0=X0, backlash=True, u_G=UG)
    t_end = 3.0 * PERIOD
    expected = backlash_events(t_end)
    assert len(expected) == 12
    hs = [2e-3, 1e-3, 5e-4]
    errors, energy_var = [], []
    for h in hs:
        tr = integrate_implicit(system, t_end, h, method=method, alpha=alpha)
        assert tr.complete
        h = tr.info["h"]
        got = [(e.time, e.before, e.after) for e in tr.events]
        # regime sequence contact -> gap -> back flank -> gap -> contact, three times
        assert [g[1:] for g in got] == [e[1:] for e in expected]
        # linear interpolation of delta across a step with |delta'| = x0 w locates the switch to O(h^2)
        assert max(abs(g[0] - e[0]) for g, e in zip(got, expected)) < 0.1 * h
        x = tr.y[0]
        errors.append(np.abs(x - x_backlash(tr.t)).max())
        # amplitudes: max x = x0 (contact), min x = -u_G - x0 (back flank); grid sampling error ~ x0 (w h)^2 / 8
        assert abs(x.max() - X0) < 1e-4 and abs(x.min() - (-UG - X0)) < 1e-4
        E = backlash_energy(x, tr.yd[0])
        energy_var.append((E.max() - E.min()) / E[0])
    order = observed_order(hs, errors)
    assert 1.8 <= order <= 2.2, (errors, order)
    if method == "newmark":
        # the trapezoidal rule keeps the energy between switches; each step across a kink of Delta F
        # costs O(h^2) (measured 1e-5 at h = 1e-3), so the energy is conserved to second order
        assert energy_var[1] < 2e-5
        assert 1.8 <= observed_order(hs, energy_var) <= 2.2
    else:
        assert energy_var[1] < 5e-5


def test_output_every_info_and_end_time():
    system = oscillator(M1, B1, K1, F0=F0_STEP)
    tr = integrate_implicit(system, 0.1, 0.003, output_every=5)  # 34 steps of 0.1/34
    h = 0.1 / 34
    assert tr.info == {"steps": 34, "newton_iterations": 34, "factorizations": 1, "h": pytest.approx(h)}
    np.testing.assert_allclose(tr.t, np.r_[np.arange(0, 34, 5), 34] * h, rtol=1e-12)
    assert tr.y.shape == tr.yd.shape == (1, len(tr.t))
    full = integrate_implicit(system, 0.1, 0.003)
    np.testing.assert_array_equal(tr.y, full.y[:, list(range(0, 34, 5)) + [34]])
    assert integrate_implicit(system, 0.1, 0.003, method="hht", alpha=-0.2).solver == "implicit-hht"


def test_invalid_arguments():
    system = oscillator(M1, B1, K1)
    with pytest.raises(ValueError, match="method"):
        integrate_implicit(system, 1.0, 0.01, method="euler")
    with pytest.raises(ValueError, match="alpha"):
        integrate_implicit(system, 1.0, 0.01, method="hht", alpha=-0.5)
    with pytest.raises(ValueError, match="alpha"):
        integrate_implicit(system, 1.0, 0.01, method="newmark", alpha=-0.1)
    with pytest.raises(ValueError, match="h ="):
        integrate_implicit(system, 1.0, 0.0)


@dataclass(frozen=True)
class NanAfter:
    t_bad: float

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t > self.t_bad, np.nan, 0.0)


def test_divergence_and_newton_failure_stop_the_run():
    # a non-finite load at t > 0.3 makes the state non-finite
    system = replace(oscillator(M1, B1, K1, F=1.0), torque=NanAfter(0.305))
    tr = integrate_implicit(system, 1.0, 0.01)
    assert not tr.complete and "non-finite" in tr.message and "t = 0.31" in tr.message
    assert tr.info["steps"] == 30 and tr.t[-1] == pytest.approx(0.30) and np.isfinite(tr.y).all()

    # a step without a switch needs 2 iterations (solve, confirm), a switch needs 3: with max_newton = 2
    # the run stops at the first contact -> gap switch (t = T1) and ends with the last good state
    system = oscillator(MB, 0.0, KB, x0=X0, backlash=True, u_G=UG)
    tr = integrate_implicit(system, 1.0, 0.01, output_every=7, max_newton=2)
    assert not tr.complete and "Newton" in tr.message and "did not converge" in tr.message
    assert tr.t[-1] == pytest.approx(tr.info["steps"] * 0.01) and abs(tr.t[-1] - T1) <= 0.011
    assert tr.t[-1] != tr.t[-2] and tr.y[0, -1] >= 0.0 and tr.events == ()


# ---------------------------------------------------------------- the full drive
@pytest.fixture(scope="module")
def drive_linear(model):
    return PiecewiseLinearSystem.from_model(model, mesh="linear")


@pytest.fixture(scope="module")
def drive_backlash(model):
    return PiecewiseLinearSystem.from_model(model, mesh="backlash")


@pytest.mark.parametrize("method,alpha", [("newmark", 0.0), ("hht", -0.1)])
def test_full_drive_linear_mesh_second_order(drive_linear, method, alpha):
    # no exact reference: the differences between h, h/2 and h/4 must shrink by 2^2 (order 2)
    runs = [integrate_implicit(drive_linear, 0.02, h, method=method, alpha=alpha, output_every=2 ** j)
            for j, h in enumerate([1e-5, 5e-6, 2.5e-6])]
    for tr in runs:
        assert tr.complete and tr.y.shape == (187, 2001)
        assert tr.events == ()
    d = [np.abs(runs[i].y - runs[i + 1].y).max() for i in range(2)]
    assert 3.6 <= d[0] / d[1] <= 4.4, d
    assert 3.6 <= (np.abs(runs[0].yd - runs[1].yd).max() / np.abs(runs[1].yd - runs[2].yd).max()) <= 4.4


def test_full_drive_backlash_solves_the_discrete_equations(drive_backlash):
    # trapezoidal rule: M (v_{n+1} - v_n) = h/2 (F_n + F_{n+1}) with F = f(t) - B v - K y - Delta F(c^T y) c,
    # Delta F taken from system.correction (eq. 29), i.e. the semi-smooth Newton solved each step exactly
    s = drive_backlash
    tr = integrate_implicit(s, 0.02, 1e-5)
    assert tr.complete and len(tr.events) >= 4
    regimes = [s.regime_of(d) for d in s.c @ tr.y]
    assert {GAP, BACK_FLANK} <= set(regimes)
    for prev, ev in zip(tr.events, tr.events[1:]):
        assert ev.before == prev.after and ev.time >= prev.time
    assert [e.after for e in tr.events][-1] == regimes[-1]
    F = s.rhs_load(tr.t) - s.B @ tr.yd - s.K @ tr.y - np.outer(s.c, s.correction(s.c @ tr.y))
    h = tr.info["h"]
    res = s.M @ np.diff(tr.yd, axis=1) - 0.5 * h * (F[:, :-1] + F[:, 1:])
    scale = 0.5 * h * (np.abs(s.B @ tr.yd) + np.abs(s.K @ tr.y)).max()
    assert np.abs(res).max() < 1e-9 * scale
    res_y = np.diff(tr.y, axis=1) - 0.5 * h * (tr.yd[:, :-1] + tr.yd[:, 1:])
    assert np.abs(res_y).max() < 1e-12 * np.abs(tr.y).max()
