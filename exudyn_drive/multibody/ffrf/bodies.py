"""The shafts as `ObjectFFRFreducedOrder` bodies (frame on an Euler-parameter node, modal coordinates on a
`NodeGenericODE2`), their markers, and the non-rotating (Eulerian) structural damping.

Each body: the point cloud of `cloud` and the component modes of `basis`; the reduced mass is the
cloud's (equal to the beam's consistent mass), the reduced stiffness the beam's plus the spin
stiffening Omega^2 Phi^T K_sc Phi at the body's steady spin (`cloud.PointCloud.spin_stiffening`).
The FE's structural damping B = beta K is non-rotating: it acts on the rate of the deflection seen
from the stator, which in the spinning frame is zeta' + Omega L_z zeta (L_z the turn generator on
the modal coordinates). `ObjectFFRFreducedOrder`'s own damping matrix would act on zeta' alone
(rotating damping: it would drag a deflection frozen in space and load the steady state), so the
damping is a separate `ObjectGenericODE2` on the modal node with damping matrix D_z = beta Phi^T K Phi
and stiffness Omega D_z L_z.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ...drive.subsystems import FlexibleBody
from ..helpers import zero_jacobian
from .basis import ComponentModes, body_stiffness
from .cloud import PointCloud


class _CloudFEM:
    """What `ObjectFFRFreducedOrderInterface` reads from a FEM interface: points, lumped masses, mode basis."""

    def __init__(self, cloud: PointCloud, Psi: np.ndarray):
        self.modeBasis = {"matrix": Psi}
        self.postProcessingModes = {}
        self._cloud = cloud

    def GetNodePositionsAsArray(self):
        return self._cloud.points

    def GetSurfaceTriangles6(self):
        return []

    def GetSurfaceTriangles(self):
        return []

    def GetMassMatrix(self, sparse=True):
        return sp.diags(np.repeat(self._cloud.masses, 3)).tocsr()

    def GetStiffnessMatrix(self, sparse=True):
        n = 3 * self._cloud.n
        return sp.csr_matrix((n, n))


@dataclass(eq=False)
class FFRFBody:
    """One flexible body in the system: its data and Exudyn item numbers.

    origin, A0: the body frame's reference position and orientation (body -> S); spin: its steady spin
    about the body x axis [rad/s]; frame_node, modal_node, object: Exudyn numbers; rings, centres:
    marker key (FE node index or arm name) -> MarkerSuperElementRigid / MarkerSuperElementPosition.
    """

    name: str
    body: FlexibleBody
    cloud: PointCloud
    modes: ComponentModes
    origin: np.ndarray
    A0: np.ndarray
    spin: float
    frame_node: int = -1
    modal_node: int = -1
    object: int = -1
    damping_object: int = -1
    rings: dict = field(default_factory=dict)
    centres: dict = field(default_factory=dict)
    K_reduced: np.ndarray | None = None
    D_reduced: np.ndarray | None = None

    @property
    def Phi(self) -> np.ndarray:
        return self.modes.Phi

    def node_local(self, k: int) -> np.ndarray:
        """Reference position of FE node k in the body frame."""
        return np.array([self.body.shaft.node_x[k], 0.0, 0.0])

    def point_global(self, local: np.ndarray) -> np.ndarray:
        return self.origin + self.A0 @ np.asarray(local, dtype=float)


def add_ffrf_body(mbs, model, fb: FFRFBody, static: bool, damping_factor: float = 1.0) -> FFRFBody:
    """Add ``fb`` to ``mbs`` (object, nodes, damping element); ``static``: no spin stiffening and no damping
    rotation term (the state the static solve looks for has no spin)."""
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.FEM import ObjectFFRFreducedOrderInterface

    Phi = fb.Phi
    Psi = fb.cloud.T @ Phi
    cms = ObjectFFRFreducedOrderInterface(_CloudFEM(fb.cloud, Psi), rigidBodyNodeType=exu.NodeType.RotationEulerParameters,
                                          roundMassMatrix=0.0, roundStiffnessMatrix=0.0)
    K = body_stiffness(model, fb.body)
    Kr = Phi.T @ K @ Phi
    Kr = 0.5 * (Kr + Kr.T)
    Om = 0.0 if static else fb.spin
    Kt = Kr + Om**2 * (Phi.T @ fb.cloud.spin_stiffening() @ Phi)
    cms.massMatrixReduced = Phi.T @ fb.cloud.mass_matrix() @ Phi
    cms.stiffnessMatrixReduced = Kt
    info = cms.AddObjectFFRFreducedOrder(mbs, positionRef=list(map(float, fb.origin)), initialVelocity=[0.0, 0.0, 0.0],
                                         rotationMatrixRef=np.asarray(fb.A0, dtype=float),
                                         initialAngularVelocity=[0.0, 0.0, 0.0], stiffnessProportionalDamping=0.0,
                                         color=[0.6, 0.6, 0.6, 1.0])
    fb.object, fb.frame_node, fb.modal_node = (int(info["oFFRFreducedOrder"]), int(info["nRigidBody"]),
                                               int(info["nGenericODE2"]))
    fb.K_reduced = Kt
    Dz = damping_factor * fb.body.beta * Kr
    fb.D_reduced = Dz
    m = Phi.shape[1]
    fb.damping_object = int(mbs.AddObject(eii.ObjectGenericODE2(
        name=f"{fb.name}_structural_damping", nodeNumbers=[fb.modal_node], massMatrix=np.zeros((m, m)),
        stiffnessMatrix=Om * Dz @ fb.modes.L_z, dampingMatrix=Dz, jacobianUserFunction=zero_jacobian(m, False))))
    for key, ids in fb.cloud.rings.items():
        fb.rings[key] = int(mbs.AddMarker(eii.MarkerSuperElementRigid(
            bodyNumber=fb.object, meshNodeNumbers=list(ids), weightingFactors=[1.0 / len(ids)] * len(ids),
            useAlternativeApproach=True)))
        fb.centres[key] = int(mbs.AddMarker(eii.MarkerSuperElementPosition(
            bodyNumber=fb.object, meshNodeNumbers=[fb.cloud.centres[key]], weightingFactors=[1.0])))
    return fb
