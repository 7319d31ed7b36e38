"""Steady rolling as the relative equilibrium of the finite-rotation drive: the run's start.

In steady rolling every spinning part turns at a constant spin omega about its own x axis, the
deflections stay frozen in space (modal coordinates zeta(t) = exp(-Omega t L_z) zeta_0, `basis`) and
the stator stands. The state at one instant then fixes the accelerations (`RollingKinematics`):
zero for every position, -(omega^2 / 4) e for the Euler parameters e of a part turning at omega,
Omega^2 L_z^2 zeta for the modal coordinates. `relative_equilibrium` finds the configuration in
which Exudyn's own equations give exactly these accelerations: Newton on the coordinates; the
residual is the initial accelerations Exudyn's generalized-alpha solver computes at a start (mass
matrix, connector and load forces, the Python mesh and creep loads, the constraints) minus the
rolling ones, with the algebraic equations; finite-difference Jacobian.

The integrator's own rolling (`spin_lag`): generalized-alpha advances a uniform rotation by slightly
less than its velocity state says, by the fraction c(rho) (omega h)^2 (c = 0.0210 at spectral radius
0.9). Two parts that spin at different speeds and are coupled by their positions (pinion and gearbox
wheel in the mesh) would then drift apart by (lag_R - lag_W) Omega_R t and the mesh would load
itself. So each part's velocity state is the one whose discrete advance keeps pace with the
wheelset, whose velocity the creep reads: omega (1 - lag(Omega_W h)) / (1 - lag(omega h)); at
200 km/h and h = 1e-5 s the rotor's state is 1.9e-7 above Omega_R (docs/ffrf.md sect. 4).
"""
from __future__ import annotations

import contextlib
import io
import time
from dataclasses import dataclass

import numpy as np

from .kinematics import ep_rates

AE_WEIGHT = 1e6  # the algebraic equations' weight against the accelerations [1/s^2 per unit]
GAUGE_WEIGHT = 1e3  # the weight of the row that holds the rolling angle of the wheelset frame
FD_STEP = 1e-7  # finite-difference step of the Jacobian (coordinates: m, Euler parameters, modal)
MAX_ITERATIONS = 12
CONVERGED = 1e-6  # converged: acceleration residual <= CONVERGED x the largest rolling acceleration (5e-9 reached)


def spin_lag(theta: float, spectral_radius: float) -> float:
    """1 - (advance per step) / (omega h) of a uniform rotation in Exudyn's generalized-alpha, theta = omega h.

    The steady discrete rotation of a unit vector (the Euler parameters turn in a plane at omega / 2, the
    constraint force radial): with z = exp(i psi), psi the advance per step, the Newmark relations
    z - 1 = h V + h^2 ((1/2 - beta) + beta z) A and (z - 1) V = h ((1 - gamma) + gamma z) A give the velocity
    state V; the lag is 1 - psi / Im(V h). Exudyn's parameters: alpha_m = (2 rho - 1) / (rho + 1),
    alpha_f = rho / (rho + 1), gamma = 1/2 + alpha_f - alpha_m, beta = (gamma + 1/2)^2 / 4."""
    rho = float(spectral_radius)
    am, af = (2.0 * rho - 1.0) / (rho + 1.0), rho / (rho + 1.0)
    gamma = 0.5 + af - am
    beta = 0.25 * (gamma + 0.5) ** 2
    psi = 0.5 * float(theta)
    if psi == 0.0:
        return 0.0
    z = np.exp(1j * psi)
    g, b = (1.0 - gamma) + gamma * z, (0.5 - beta) + beta * z
    V = (z - 1.0) / (1.0 + b * (z - 1.0) / g)  # h = 1
    return float(1.0 - psi / V.imag)


@dataclass(frozen=True)
class RollingKinematics:
    """Velocities and accelerations of steady rolling as functions of the system coordinates q (ODE2).

    spins: Euler-parameter node -> velocity-state spin about its x axis [rad/s]; modal: modal node ->
    (spin, L_z); ltg: node -> global ODE2 indices; ref: node -> reference coordinates; gauge_node: the node
    whose rolling angle the Newton holds (the wheelset frame); h, spectral_radius: the integrator the spins'
    velocity states are corrected for (`spin_lag`): a run at another step starts slightly off steady rolling."""

    n: int
    spins: dict
    modal: dict
    ltg: dict
    ref: dict
    ep_nodes: tuple
    gauge_node: int
    h: float
    spectral_radius: float

    def _ep(self, q: np.ndarray, node: int) -> np.ndarray:
        return self.ref[node][3:7] + q[self.ltg[node][3:7]]

    def velocities(self, q: np.ndarray) -> np.ndarray:
        v = np.zeros(self.n)
        for k, om in self.spins.items():
            v[self.ltg[k][3:7]] = ep_rates(self._ep(q, k), np.array([om, 0.0, 0.0]))
        for k, (om, Lz) in self.modal.items():
            v[self.ltg[k]] = -om * Lz @ q[self.ltg[k]]
        return v

    def accelerations(self, q: np.ndarray) -> np.ndarray:
        a = np.zeros(self.n)
        for k, om in self.spins.items():
            a[self.ltg[k][3:7]] = -(om ** 2 / 4.0) * self._ep(q, k)
        for k, (om, Lz) in self.modal.items():
            a[self.ltg[k]] = om ** 2 * Lz @ (Lz @ q[self.ltg[k]])
        return a

    def normalized(self, q: np.ndarray) -> np.ndarray:
        """q with every node's Euler parameters of unit length."""
        q = q.copy()
        for k in self.ep_nodes:
            ep = self._ep(q, k)
            q[self.ltg[k][3:7]] = ep / np.linalg.norm(ep) - self.ref[k][3:7]
        return q

    def gauge_row(self, q: np.ndarray) -> np.ndarray:
        """d(rolling angle of the gauge node) / dq: the local x component of 2 G(e) de."""
        e0, e1, e2, e3 = self._ep(q, self.gauge_node)
        row = np.zeros(self.n)
        row[self.ltg[self.gauge_node][3:7]] = 2.0 * np.array([-e1, e0, e3, -e2])
        return row


def rolling_kinematics(builder, h: float, spectral_radius: float) -> RollingKinematics:
    """The `RollingKinematics` of a built, assembled drive, the spins corrected by `spin_lag` at the step h."""
    mbs = builder.mbs
    sd = mbs.systemData
    om_W = builder.omega_W
    lag_W = spin_lag(om_W * h, spectral_radius)

    def state_spin(om: float) -> float:
        return om * (1.0 - lag_W) / (1.0 - spin_lag(om * h, spectral_radius))

    spins = {fb.frame_node: state_spin(fb.spin) for fb in builder.bodies.values()}
    spins.update({builder.items.nodes[n]: state_spin(builder.omega_R) for n in (17, 18)})
    spins[builder.items.nodes[19]] = state_spin(om_W)
    modal = {fb.modal_node: (state_spin(fb.spin), fb.modes.L_z) for fb in builder.bodies.values()}
    nodes = range(sd.NumberOfNodes())
    ltg = {k: np.asarray(sd.GetNodeLTGODE2(k), dtype=int) for k in nodes}
    ref = {k: np.asarray(mbs.GetNodeParameter(k, "referenceCoordinates"), dtype=float) for k in nodes}
    ep_nodes = tuple(k for k in nodes if mbs.GetNode(k)["nodeType"] == "RigidBodyEP")
    return RollingKinematics(n=int(sd.ODE2Size()), spins=spins, modal=modal, ltg=ltg, ref=ref,
                             ep_nodes=ep_nodes, gauge_node=builder.bodies["wheelset"].frame_node, h=float(h),
                             spectral_radius=float(spectral_radius))


class _Accelerations:
    """Exudyn's initial accelerations and algebraic equations at a state (q, v), by its own solver."""

    def __init__(self, mbs, sim):
        import exudyn as exu

        self.mbs, self.sim = mbs, sim
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.initial = exu.ConfigurationType.Initial
        self.n = int(mbs.systemData.ODE2Size())
        self.count = 0

    def __call__(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sd = self.mbs.systemData
        sd.SetODE2Coordinates([float(x) for x in q], configuration=self.initial)
        sd.SetODE2Coordinates_t([float(x) for x in v], configuration=self.initial)
        with contextlib.redirect_stdout(io.StringIO()):
            self.solver.InitializeSolver(self.mbs, self.sim)
        a = np.array(sd.GetODE2Coordinates_tt(), dtype=float)
        self.solver.ComputeAlgebraicEquations(self.mbs, False)
        ae = np.array(self.solver.GetSystemResidual(), dtype=float)[self.n:]
        self.solver.FinalizeSolver(self.mbs, self.sim)
        self.count += 1
        return a, ae


def relative_equilibrium(builder, kin: RollingKinematics, sim, q_guess: np.ndarray,
                         max_iterations: int = MAX_ITERATIONS) -> tuple[np.ndarray, np.ndarray, dict]:
    """(q, v, info): the configuration of steady rolling nearest ``q_guess`` and its velocities.

    ``sim``: Exudyn's settings of the run (its generalized-alpha computes the initial accelerations). Newton
    with a finite-difference Jacobian, refreshed when a step does not reduce the residual four times; stops
    when the residual no longer falls (the floor of the Python loads' and Exudyn's numerical derivatives,
    about 1e-4 of the accelerations of 1e4 on the default data) or after ``max_iterations``."""
    t0 = time.perf_counter()
    acc = _Accelerations(builder.mbs, sim)
    n = kin.n

    def residual(q):
        a, ae = acc(q, kin.velocities(q))
        return np.concatenate([a - kin.accelerations(q), AE_WEIGHT * ae])

    def jacobian(q, r):
        J = np.zeros((r.size + 1, n))
        for j in range(n):
            x = q.copy()
            x[j] += FD_STEP
            J[:-1, j] = (residual(x) - r) / FD_STEP
        J[-1] = GAUGE_WEIGHT * kin.gauge_row(q)
        return J

    q = kin.normalized(np.asarray(q_guess, dtype=float))
    r = residual(q)
    r0 = float(np.abs(r[:n]).max())
    best = (float(np.abs(r).max()), q, r)
    J, jacobians, stalled, it = jacobian(q, r), 1, 0, 0
    history = [r0]
    for it in range(1, max_iterations + 1):
        dq = -np.linalg.lstsq(J, np.concatenate([r, [0.0]]), rcond=None)[0]
        q_new = kin.normalized(q + dq)
        r_new = residual(q_new)
        size = float(np.abs(r_new).max())
        history.append(float(np.abs(r_new[:n]).max()))
        if size < best[0]:
            best, stalled = (size, q_new, r_new), 0
        else:
            stalled += 1
        if size > 0.25 * float(np.abs(r).max()) and stalled == 0:
            J, jacobians = jacobian(q_new, r_new), jacobians + 1
        q, r = q_new, r_new
        if stalled >= 2:
            break
    _, q, r = best
    a_rel = float(np.abs(r[:n]).max())
    a_max = float(np.abs(kin.accelerations(q)).max())
    info = {"method": "relative equilibrium (Newton on Exudyn's initial accelerations)",
            "converged": bool(a_rel <= CONVERGED * max(a_max, 1.0)),
            "h_s": kin.h, "spectral_radius": kin.spectral_radius, "iterations": it,
            "jacobians": jacobians, "residual_evaluations": acc.count,
            "acceleration_residual_start": r0, "acceleration_residual": a_rel,
            "acceleration_residual_history": history,
            "algebraic_residual": float(np.abs(r[n:]).max() / AE_WEIGHT),
            "rolling_accelerations_max": a_max,
            "spin_states_rad_s": {"rotor": kin.spins[builder.bodies["rotor"].frame_node],
                                  "wheelset": kin.spins[builder.bodies["wheelset"].frame_node]},
            "seconds": time.perf_counter() - t0}
    return q, kin.velocities(q), info
