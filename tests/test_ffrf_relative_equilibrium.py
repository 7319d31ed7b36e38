"""The start of the finite-rotation run: the integrator's spin lag and the relative equilibrium of steady rolling."""
import contextlib
import io

import numpy as np
import pytest
import scipy.linalg as sl

from exudyn_drive.multibody.ffrf.kinematics import ep_rates
from exudyn_drive.multibody.ffrf.relative_equilibrium import rolling_kinematics, spin_lag
from exudyn_drive.multibody.ffrf.solver_settings import settings

exu = pytest.importorskip("exudyn")


def test_spin_lag_of_the_trapezoidal_rule_is_its_cayley_transform():
    """rho = 1 is the trapezoidal rule, which turns a rotation by psi per step into the velocity 2 tan(psi / 2) / h
    (its Cayley transform; textbook); the Euler parameters turn by psi = theta / 2, so the lag is
    1 - (theta / 4) / tan(theta / 4), theta^2 / 48 for small theta."""
    for theta in (1e-3, 3.1e-3, 0.05, 0.3):
        exact = 1.0 - (theta / 4.0) / np.tan(theta / 4.0)
        assert spin_lag(theta, 1.0) == pytest.approx(exact, rel=1e-6, abs=1e-15)
    assert spin_lag(3.1e-3, 1.0) == pytest.approx(3.1e-3 ** 2 / 48.0, rel=1e-5)


def _lone_body_lag(omega: float, h: float, rho: float, steps: int = 300) -> float:
    """A symmetric rigid body spinning about its axis, no load, in Exudyn's generalized-alpha: 1 - (its advance
    over steps 100..steps) / (its velocity state times the time)."""
    import exudyn.utilities as eu

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ep0 = np.array(eu.eulerParameters0, dtype=float)
    n = mbs.AddNode(eu.NodeRigidBodyEP(referenceCoordinates=[0.0, 0.0, 0.0, *ep0],
                                       initialVelocities=[0.0, 0.0, 0.0, *ep_rates(ep0, np.array([omega, 0.0, 0.0]))]))
    inertia = eu.RigidBodyInertia(mass=100.0, inertiaTensor=np.diag([2.0, 1.0, 1.0]))
    mbs.AddObject(eu.ObjectRigidBody(mass=100.0, inertia=inertia.GetInertia6D(), nodeNumber=n))
    s_ep = mbs.AddSensor(eu.SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates))
    s_w = mbs.AddSensor(eu.SensorNode(nodeNumber=n, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.AngularVelocityLocal))
    mbs.Assemble()
    sim = settings(steps * h, h, h, spectral_radius=rho)
    sim.timeIntegration.newton.relativeTolerance = 1e-13
    sim.timeIntegration.newton.absoluteTolerance = 1e-15
    with contextlib.redirect_stdout(io.StringIO()):
        mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    ep = mbs.GetSensorStoredData(s_ep)[:, 4:8] + ep0
    angle = np.unwrap(2.0 * np.arctan2(ep[:, 1], ep[:, 0]))
    w = mbs.GetSensorStoredData(s_w)[:, 1]
    k0 = 100
    return 1.0 - (angle[-1] - angle[k0]) / (np.mean(w[k0:]) * (len(angle) - 1 - k0) * h)


@pytest.mark.parametrize("omega, h, rho", [(314.6, 1e-5, 0.9), (89.3, 1e-5, 0.9), (314.6, 2e-5, 0.8)])
def test_spin_lag_is_what_exudyns_generalized_alpha_does_to_a_spinning_rigid_body(omega, h, rho):
    """The closed form against Exudyn's own integrator (a second, independent evaluation): the lone body's advance
    falls behind its velocity state by spin_lag(omega h) (2.1e-7 for the rotor at 200 km/h, h = 1e-5 s)."""
    measured = _lone_body_lag(omega, h, rho)
    assert measured == pytest.approx(spin_lag(omega * h, rho), rel=2e-3)


@pytest.fixture(scope="module")
def built():
    """The drive built and put at the linear static state carried into finite rotations (no solve)."""
    from exudyn_drive.api import paper_case
    from exudyn_drive.multibody.options import BuildOptions
    from exudyn_drive.multibody.ffrf.steady import apply_state, initial_state
    from exudyn_drive.multibody.ffrf.system import add_ffrf_drive

    model = paper_case()
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    b = add_ffrf_drive(mbs, model, BuildOptions(bodies="ffrf"))
    mbs.Assemble()
    apply_state(mbs, initial_state(b, model.static_state))
    mbs.Assemble()
    return SC, b


def test_rolling_accelerations_are_the_time_derivative_of_the_rolling_velocities(built):
    """RollingKinematics against a central difference along the rolling motion itself: each Euler-parameter node
    turned about its x axis by omega dt, each modal vector by exp(-Omega dt L_z)."""
    _, b = built
    kin = rolling_kinematics(b, 1e-5, 0.9)
    q = np.array(b.mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
    assert np.abs(q[kin.ltg[b.bodies["rotor"].modal_node]]).max() > 1e-4  # a deflected rotor: the test has teeth

    def rolled(dt):
        x = q.copy()
        for k, om in kin.spins.items():
            i = kin.ltg[k][3:7]
            e = kin.ref[k][3:7] + q[i]
            c, s = np.cos(om * dt / 2), np.sin(om * dt / 2)  # e * (c, s, 0, 0): a turn about the body's x
            x[i] = np.array([e[0] * c - e[1] * s, e[0] * s + e[1] * c, e[2] * c + e[3] * s, e[3] * c - e[2] * s]) - kin.ref[k][3:7]
        for k, (om, Lz) in kin.modal.items():
            x[kin.ltg[k]] = sl.expm(-om * dt * Lz) @ q[kin.ltg[k]]
        return x

    dt = 1e-6
    v_fd = (rolled(dt) - rolled(-dt)) / (2 * dt)
    a_fd = (kin.velocities(rolled(dt)) - kin.velocities(rolled(-dt))) / (2 * dt)
    v, a = kin.velocities(q), kin.accelerations(q)
    assert np.abs(v_fd - v).max() <= 1e-6 * np.abs(v).max()
    assert np.abs(a_fd - a).max() <= 1e-6 * np.abs(a).max()


def test_the_start_is_the_relative_equilibrium_and_steady_rolling_stays_there():
    """Exudyn's accelerations at the start equal the rolling ones to 1e-7 of their size (the static configuration
    spun up: 1e-4), and 2 ms of steady rolling (200 steps) keep the mesh force and the spins within 1e-6 (the
    gate of check (a); the static configuration spun up, without the Newton, rings by 1e-5 within 0.2 ms)."""
    from exudyn_drive.api import paper_case
    from exudyn_drive.multibody.ffrf.run import run_ffrf

    r = run_ffrf(paper_case(), t_end=0.002, fault=False)
    st = r.info["ffrf"]["start"]
    assert st["converged"] and st["h_s"] == 1e-5 and st["spectral_radius"] == 0.9
    assert st["acceleration_residual"] <= 1e-7 * st["rolling_accelerations_max"]
    assert st["acceleration_residual"] <= 1e-3 * st["acceleration_residual_start"]
    assert st["algebraic_residual"] <= 1e-12
    for name in ("gear_mesh_force", "rotor_speed", "wheelset_speed"):
        v = r.exudyn_signals[name]
        assert np.abs(v / v[0] - 1.0).max() <= 1e-6, name
    assert r.exudyn_signals["rotor_speed"][0] == pytest.approx(st["spin_states_rad_s"]["rotor"], rel=1e-9)
