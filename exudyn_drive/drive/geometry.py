"""Where every node sits and how its coordinates turn into motion in the stator frame S.

Frames (docs/model.md sect. 2): S has its origin at the stator centre of gravity (point 20),
x along the axle, y up, z forward. Hollow shaft, wheelset and gearbox wheel frames are
parallel to S; the rotor frame RM is S turned half a turn about y, T_S,RM = diag(-1, 1, -1)
(paper, after eq. 6).

The basic operation is the *point motion*: the 6 x 187 matrix that maps q to the translation
and small rotation (components in S) of a material point p rigidly attached to a node,
u_p = A u_n + (A phi_n) x (p - x_n) = A u_n + R^T A phi_n, the form of the paper's
T_i,20 = [E, R_i^T] (eq. 10) and T_19,20 (eq. 15).
"""
from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from ..fe.rigid import cross_matrix
from ..parameters.schema import DriveParameters
from . import dofs

T_S_RM = np.diag([-1.0, 1.0, -1.0])  # paper, after eq. (6)
GROUND = 0  # pseudo node number of the bogie frame (fixed)


@dataclass(frozen=True)
class DriveGeometry:
    """Positions (in S) and frames of the drive's nodes, from the parameter layout."""

    positions: dict[int, np.ndarray]
    frames: dict[int, np.ndarray]  # A: node components -> S components

    @classmethod
    def from_parameters(cls, p: DriveParameters) -> "DriveGeometry":
        lay = p.layout
        pos: dict[int, np.ndarray] = {}
        frames: dict[int, np.ndarray] = {}
        axis_rm = np.array([lay.rotor_axis_y, lay.rotor_axis_z])
        for k, node in enumerate(dofs.ROTOR_SHAFT_NODES):
            pos[node] = np.array([lay.rotor_x_origin - p.rotor.node_x[k], *axis_rm])
        pos[17] = np.array([lay.rotor_x_origin - p.rotor.ring_17_x, *axis_rm])
        pos[18] = np.array([lay.rotor_x_origin - p.rotor.ring_18_x, *axis_rm])
        for node in range(1, 19):
            frames[node] = T_S_RM
        p19 = np.array(lay.point_19, dtype=float)
        pos[19] = p19
        pos[20] = np.zeros(3)
        for k, node in enumerate(dofs.HOLLOW_NODES):
            pos[node] = np.array([p.hollow_shaft.node_x[k], p19[1], p19[2]])
        for k, node in enumerate(dofs.WHEELSET_NODES):
            pos[node] = np.array([p.wheelset.node_x[k], p19[1], p19[2]])
        for node in (19, 20, *dofs.HOLLOW_NODES, *dofs.WHEELSET_NODES):
            frames[node] = np.eye(3)
        return cls(pos, frames)

    def node_motion(self, node: int) -> np.ndarray:
        """6 x 187: [translation; rotation] of the node in S components, at the node itself.

        Node 19 (gearbox wheel) follows eq. (15): q_19 = T_19,20 q_20 + [0, 0, 0, phi_19, 0, 0].
        The ground (node 0) has no motion.
        """
        G = np.zeros((6, dofs.N_DOF))
        if node == GROUND:
            return G
        if node == 19:
            G[:] = self.point_motion(20, self.positions[19])
            G[3, dofs.index("phi_19")] += 1.0
            return G
        A = self.frames[node]
        s = dofs.node_start(node)
        G[0:3, s:s + 3] = A
        G[3:6, s + 3:s + 6] = A
        return G

    def point_motion(self, node: int, point: np.ndarray) -> np.ndarray:
        """6 x 187: motion of the material point ``point`` (in S) rigidly attached to ``node``."""
        G = self.node_motion(node)
        if node == GROUND:
            return G
        r = np.asarray(point, dtype=float) - self.positions[node]
        lever = np.block([[np.eye(3), cross_matrix(r).T], [np.zeros((3, 3)), np.eye(3)]])
        return lever @ G
