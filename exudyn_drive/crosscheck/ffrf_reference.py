"""The linear models the finite-rotation drive is measured against (docs/ffrf.md).

* `ritz_basis`: the FFRF bodies' own component-mode reduction on the paper's 187 coordinates
  (per body its six rigid modes about the body origin and its component modes; every other
  coordinate kept), so the matrix model and the FFRF share the truncation;
* `comparison_system`: eq. (27) with what makes the paper's model the small-motion limit of the
  finite-rotation drive: the gearbox wheel's inertia coupled to the stator's turn (`model.gearbox_wheel_coupling`,
  on in the default data: a rigid wheel turning in the stator has I_G (phi_19' + phi_20')^2 / 2, the
  paper's block-diagonal M of eq. 4 puts I_G on phi_19 alone), and the gyroscopic terms at the
  spins of rolling at s0 (v (1 + s0) / r rather than v / r).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..drive import dofs
from ..drive.model import DriveModel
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


def comparison_system(model: DriveModel, mesh: str = "linear", bodies: dict | None = None,
                      coupled_wheel: bool = True, creep_spins: bool = True) -> PiecewiseLinearSystem:
    """Eq. (27) with the wheel coupling (``coupled_wheel``: on whatever the data say; False: as the data
    say) and the rolling spins (the FFRF's small-motion limit); reduced on the FFRF bodies' basis when
    ``bodies`` is given."""
    m = model.with_switches(gearbox_wheel_coupling=True) if coupled_wheel else model
    s = PiecewiseLinearSystem.from_model(m, mesh)
    if creep_spins and m.params.model.gyroscopic:  # Omega G scales with the spin: v (1 + s0) / r, not v / r
        s = replace(s, B=s.B + m.s0 * m.G)  # (the static state does not depend on B)
    return s if bodies is None else s.condensed(ritz_basis(m, bodies))
