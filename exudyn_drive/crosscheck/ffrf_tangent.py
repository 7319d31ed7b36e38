"""The finite-rotation drive at rest, in the coordinates of its linear reference: forces and tangent stiffness.

The FFRF drive's state is taken as the paper state q = q_0 + V eta (V the Ritz basis of the FFRF's
component modes, `ffrf_reference.ritz_basis`, the coordinates of check (b)'s reference) carried into
finite rotations (`steady.initial_state`: x(eta)). At rest its generalized forces are

    Q(eta) = J(eta)^T f(x(eta)),   J = dx/deta,

f Exudyn's ODE2 forces (`MainSolverStatic.ComputeODE2RHS`: the bodies' elastic forces, connectors,
mesh, creep and motor loads). The chart keeps every joint and Euler-parameter constraint, so the
constraint forces do no work along it and Q is the whole generalized force. The tangent stiffness

    K_t = -dQ/deta = -J^T df/deta - sum_i f_i d^2 x_i / deta^2

(central differences; the second term, the chart's curvature, vanishes where f does). Unloaded, K_t is
the linear model's V^T K V (tests/test_ffrf_static_tangent.py); loaded, its change is the static
load's stiffness (validation/ffrf_load_stiffness.py, docs/ffrf.md (b)).
"""
from __future__ import annotations

import contextlib
import io

import numpy as np

from ..drive import dofs
from ..drive.model import DriveModel
from ..multibody.ffrf.builder import FFRFDriveBuilder, steady_torque
from ..multibody.ffrf.options import FFRFOptions
from ..multibody.ffrf.steady import at_rest, initial_state
from ..multibody.options import BuildOptions

EPS = 1e-6  # finite-difference step of J and df/deta (eta: m, rad, modal units)
EPS_CURVATURE = 1e-4  # step of the second differences of f . x(eta)


def static_drive(model: DriveModel, loaded: bool = True, q: np.ndarray | None = None) -> FFRFDriveBuilder:
    """The finite-rotation drive at rest (linear mesh and creep): under the steady loads at the linear static
    state (or at the paper state ``q``), or (``loaded=False``) without the motor torque at the reference
    configuration (q = 0; the creep's static force is then left out by `StaticTangent`, ``zeroed``)."""
    import exudyn as exu

    mbs = exu.SystemContainer().AddSystem()
    torque = steady_torque(model) if loaded else (lambda t, ops: ops.const(0.0))
    b = FFRFDriveBuilder(mbs, model, FFRFOptions.from_value(BuildOptions(bodies="ffrf").ffrf_modes), static=True,
                         torque=torque, backlash=False, creep="linear")
    b.build()
    mbs.Assemble()
    if q is None:
        q = model.static_state if loaded else np.zeros(dofs.N_DOF)
    at_rest(b, q)
    mbs.Assemble()
    b.hub.pre_step(mbs, 0.0)
    return b


class StaticTangent:
    """Generalized forces and tangent stiffness of the static drive ``b`` in the coordinates eta (q = q0 + V eta).

    ``zeroed``: key prefixes of the hub's mesh and creep loads (``"mesh_"``, ``"creep_"``) left out of f, to
    split the stiffness by item (the connectors are switched off by their ``activeConnector`` instead); it
    wraps the hub's ``update`` of this drive.
    """

    def __init__(self, b: FFRFDriveBuilder, V: np.ndarray, q0: np.ndarray | None = None):
        import exudyn as exu

        self.b, self.mbs, self.V = b, b.mbs, V
        self.q0 = b.model.static_state if q0 is None else np.asarray(q0, dtype=float)
        sd = self.mbs.systemData
        self.n = int(sd.ODE2Size())
        self.ltg = {k: np.asarray(sd.GetNodeLTGODE2(k), dtype=int) for k in range(sd.NumberOfNodes())}
        self.solver = exu.MainSolverStatic()
        with contextlib.redirect_stdout(io.StringIO()):
            self.solver.InitializeSolver(self.mbs, exu.SimulationSettings())
        self.zeroed: tuple[str, ...] = ()  # hub loads (key prefixes) left out of f
        hub, update = b.hub, b.hub.update

        def update_without(t, q=None, qt=None):
            update(t, q, qt)
            for key in hub.values:
                if key.startswith(self.zeroed):
                    hub.values[key] = [0.0, 0.0, 0.0]
        hub.update = update_without

    def coordinates(self, eta: np.ndarray) -> np.ndarray:
        x = np.zeros(self.n)
        for node, (c, _) in initial_state(self.b, self.q0 + self.V @ eta).items():
            x[self.ltg[node]] = c
        return x

    def forces(self, x: np.ndarray) -> np.ndarray:
        sd = self.mbs.systemData
        sd.SetODE2Coordinates(x.tolist())
        sd.SetODE2Coordinates_t([0.0] * self.n)
        self.solver.ComputeODE2RHS(self.mbs)
        return np.asarray(self.solver.GetSystemResidual())[:self.n].copy()

    def linear_part(self, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, list]:
        """(J, Q, the perturbed coordinates): J = dx/deta and Q = J^T f at eta."""
        m = eta.size
        xs = [(self.coordinates(eta + e), self.coordinates(eta - e)) for e in np.eye(m) * EPS]
        J = np.column_stack([(xp - xm) / (2 * EPS) for xp, xm in xs])
        return J, J.T @ self.forces(self.coordinates(eta)), xs

    def force_stiffness(self, J: np.ndarray, xs: list) -> np.ndarray:
        """-J^T df/deta with the items now active."""
        D = np.column_stack([(self.forces(xp) - self.forces(xm)) / (2 * EPS) for xp, xm in xs])
        return -(J.T @ D)

    def curvature(self, eta: np.ndarray) -> np.ndarray:
        """-d^2 (f . x(eta)) / deta^2 with f held at eta: the chart's share (only coordinates x depends on nonlinearly)."""
        m, x0 = eta.size, self.coordinates(eta)
        f = self.forces(x0)

        def phi(e):
            return float(f @ self.coordinates(e))

        E = np.eye(m) * EPS_CURVATURE
        bent = {k for k in range(m) if np.abs(self.coordinates(eta + E[k]) + self.coordinates(eta - E[k])
                                              - 2 * x0).max() > 1e-12}
        C = np.zeros((m, m))
        for k in sorted(bent):
            for j in range(m):
                if j in bent and j < k:
                    continue
                C[k, j] = C[j, k] = -(phi(eta + E[k] + E[j]) - phi(eta + E[k] - E[j]) - phi(eta - E[k] + E[j])
                                      + phi(eta - E[k] - E[j])) / (4 * EPS_CURVATURE**2)
        return C
