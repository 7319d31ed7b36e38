"""The linear models the finite-rotation drive is measured against (docs/ffrf.md).

* `ritz_basis`: the FFRF bodies' own component-mode reduction on the paper's 187 coordinates
  (per body its six rigid modes about the body origin and its component modes; every other
  coordinate kept), so the matrix model and the FFRF share the truncation;
* `comparison_system`: eq. (27) with options that make the paper's model the small-motion limit of
  the finite-rotation drive: the gearbox wheel's inertia coupled to the stator's turn (the paper's
  block-diagonal M of eq. 4 puts I_G on phi_19 alone, a rigid wheel turning in the stator has
  I_G (phi_19' + phi_20')^2 / 2), and the gyroscopic terms at the spins of rolling at s0
  (v (1 + s0) / r rather than v / r).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..drive import dofs
from ..drive.model import DriveModel, static_state
from ..reference.system import PiecewiseLinearSystem


def ritz_basis(model: DriveModel, bodies: dict) -> np.ndarray:
    """V (187, n): [rigid modes, component modes] of every FFRF body on its nodes, identity elsewhere."""
    cols, covered = [], set()
    for fb in bodies.values():
        idx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in fb.body.nodes])
        B = np.hstack([fb.modes.R, fb.Phi])
        V = np.zeros((dofs.N_DOF, B.shape[1]))
        V[idx] = B
        cols.append(V)
        covered |= set(idx.tolist())
    rest = [i for i in range(dofs.N_DOF) if i not in covered]
    E = np.zeros((dofs.N_DOF, len(rest)))
    E[rest, np.arange(len(rest))] = 1.0
    return np.hstack(cols + [E])


def wheel_coupling(model: DriveModel) -> np.ndarray:
    """The mass matrix term the paper drops: I_G (phi_19' phi_20' + phi_20' phi_19') (187 x 187)."""
    M = np.zeros((dofs.N_DOF, dofs.N_DOF))
    i, j = dofs.index("phi_19"), dofs.index("phi_20")
    M[i, j] = M[j, i] = model.params.gearbox_wheel.I_G
    return M


def comparison_system(model: DriveModel, mesh: str = "linear", bodies: dict | None = None,
                      coupled_wheel: bool = True, creep_spins: bool = True) -> PiecewiseLinearSystem:
    """Eq. (27) with the wheel coupling and the rolling spins (the FFRF's small-motion limit); reduced on the
    FFRF bodies' basis when ``bodies`` is given."""
    s = PiecewiseLinearSystem.from_model(model, mesh)
    M, B = s.M, s.B
    if coupled_wheel:
        M = M + wheel_coupling(model)
    if creep_spins and model.params.model.gyroscopic:
        B = B + model.s0 * model.G  # Omega G scales with the spin: v (1 + s0) / r instead of v / r
    s = replace(s, M=M, B=B, y0=static_state(M, s.K, s.f_static, s.rigid_mode))
    return s if bodies is None else s.condensed(ritz_basis(model, bodies))
