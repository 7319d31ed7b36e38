"""Paper coordinates and Exudyn coordinates: the node frames turned into S, and the map after assembly.

Every Exudyn node of the small-rotation model has its coordinates in the stator frame S; a paper
node's coordinates are in its own frame (the rotor frame for nodes 1-18, `DriveGeometry.frames`).
Both frames are axis-aligned, so the turn is a sign per coordinate, read off the geometry.
"""
from __future__ import annotations

import numpy as np

from ..drive import dofs
from ..drive.geometry import DriveGeometry
from ..drive.model import DriveModel


def node_signs(geom: DriveGeometry, node: int) -> np.ndarray:
    """Diagonal of the map paper coordinates of ``node`` -> S components (blockdiag(A, A), A = its frame)."""
    if node == 19:
        return np.ones(1)  # phi_19 about the gearbox wheel axis, parallel to x_S
    A = geom.frames[node]
    if not np.array_equal(np.abs(A), np.eye(3)):
        raise ValueError(f"node {node}: its frame is not axis-aligned with S; the small-rotation build turns "
                         "node coordinates into S by signs only")
    return np.concatenate([np.diag(A), np.diag(A)]).astype(float)


def paper_to_global(geom: DriveGeometry) -> np.ndarray:
    """The 187 signs s with q_S = s * q_paper (node-wise, paper order)."""
    return np.concatenate([node_signs(geom, n) for n in range(1, 33)])


def indices_and_signs(geom: DriveGeometry, nodes) -> tuple[np.ndarray, np.ndarray]:
    """The paper indices of a list of nodes (in the list's order) and their signs into S."""
    idx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in nodes])
    return idx, np.concatenate([node_signs(geom, n) for n in nodes])


def coordinate_map(mbs, model: DriveModel, nodes: dict, reduced: dict,
                   modal_nodes: dict) -> tuple[np.ndarray, np.ndarray]:
    """(P, R) after ``mbs.Assemble()``: q_exu = P q_paper and q_paper = R q_exu.

    P is a signed permutation on the nodes (zero rows for auxiliary coordinates); for Craig-Bampton
    bodies R rebuilds the interior nodes with the reduction's T and P projects (P R = I).
    """
    geom = model.geometry
    n_ode2 = mbs.systemData.ODE2Size()
    P = np.zeros((n_ode2, dofs.N_DOF))
    R = np.zeros((dofs.N_DOF, n_ode2))
    for node, ni in nodes.items():
        if not isinstance(node, int):
            continue
        i0 = mbs.GetNodeODE2Index(ni)
        idx, signs = indices_and_signs(geom, [node])
        P[i0 + np.arange(len(idx)), idx] = signs
        R[idx, i0 + np.arange(len(idx))] = signs
    for body in model.bodies:
        if body.name not in reduced:
            continue
        cb, bnodes = reduced[body.name]
        nb = cb.n_boundary
        pidx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in body.nodes])
        _, sb = indices_and_signs(geom, bnodes)
        e_b = np.concatenate([mbs.GetNodeODE2Index(nodes[n]) + np.arange(6) for n in bnodes])
        R[np.ix_(pidx, e_b)] = cb.T[:, :nb] * sb[None, :]
        if cb.n_fixed:
            e_m = mbs.GetNodeODE2Index(modal_nodes[body.name]) + np.arange(cb.n_fixed)
            R[np.ix_(pidx, e_m)] = cb.T[:, nb:]
            P[np.ix_(e_m, pidx)] = cb.projection[nb:, :]
    return P, R
