"""The finite-rotation drive's couplings between two spinning parts are axisymmetric.

Steady rolling turns both sides of a clutch together about the shaft axis while their relative tilt
beta (the static deflection) stays frozen in space, so in the connector's frame the tilt turns at
the spin. An axisymmetric elastic coupling then carries the same torsional torque at every turn
gamma. Reference values from the geometry of rotations, not from our code: the Tait-Bryan (xyz) angles
of a pure tilt (0, beta cos gamma, beta sin gamma) have the x angle
beta^2 / 4 sin(2 gamma) + O(beta^4) (expand R_x(a) R_y(b) R_z(c) to second order), while the x
component of its rotation vector is zero at any gamma.
"""
from __future__ import annotations

import exudyn as exu
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from exudyn_drive.multibody.ffrf.builder import coupling_connector

K_CLUTCH = [1e7, 5e7, 5e7, 2e6, 1e6, 1e6]  # the default data's claw clutch [N/m, N m/rad]
BETA = np.array([0.0, 0.0045, 0.0106])  # relative tilt [rad], about the default static state's at the claw clutch
PHI0 = 0.019  # static twist [rad] of the clutch carrying the steady torque


def connector_torque(gamma: float, spin: float) -> np.ndarray:
    """TorqueLocal of a clutch-like connector between two bodies turned together by gamma about x, the
    second twisted by PHI0 and tilted by BETA (frozen in space, i.e. before the common turn)."""
    import exudyn.itemInterface as eii
    from exudyn.utilities import RigidBodyInertia

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    turn = Rotation.from_rotvec([gamma, 0.0, 0.0])
    A0 = turn.as_matrix()
    A1 = (Rotation.from_rotvec(BETA) * turn * Rotation.from_rotvec([PHI0, 0.0, 0.0])).as_matrix()
    inertia = RigidBodyInertia(mass=10.0, inertiaTensor=np.diag([1.0, 1.0, 1.0]))
    bodies = [mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.0, 0.0, 0.0], referenceRotationMatrix=A,
                                  nodeType=exu.NodeType.RotationEulerParameters) for A in (A0, A1)]
    markers = [mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=b, localPosition=[0.0, 0.0, 0.0])) for b in bodies]
    c = mbs.AddObject(coupling_connector(eii, "clutch", markers, K_CLUTCH, np.zeros(6), spin, spin,
                                         compensate=False))
    mbs.Assemble()
    return np.asarray(mbs.GetObjectOutput(c, exu.OutputVariableType.TorqueLocal))


def test_a_coupling_between_spinning_parts_carries_the_same_torsion_torque_at_every_turn():
    gammas = np.linspace(0.0, np.pi, 9)
    m_x = np.array([connector_torque(g, spin=89.3)[0] for g in gammas])
    # the torsion torque k_phi * PHI0 (rotation-vector x of R_x(PHI0) S(beta) differs by O(PHI0 beta^2))
    assert m_x.mean() == pytest.approx(K_CLUTCH[3] * PHI0, rel=1e-4)
    assert np.ptp(m_x) < 1e-9 * abs(m_x.mean())


def test_tait_bryan_angles_would_add_a_twice_per_revolution_torque_of_k_beta_squared_over_four():
    """What the connector measures when it is not told both sides spin (one side standing): the
    artefact the intrinsic measure removes, with its closed-form size."""
    gammas = np.linspace(0.0, np.pi, 17)
    m_x = np.array([connector_torque(g, spin=0.0)[0] for g in gammas])
    amplitude = np.ptp(m_x) / 2
    beta = np.linalg.norm(BETA)
    assert amplitude == pytest.approx(K_CLUTCH[3] * beta**2 / 4, rel=0.05)  # 66 N m; PHI0 shifts it by a few %
