"""Energy balance of a run: E(t) - E(0) = input work - dissipated energy (a diagnostic).

E = 1/2 q'^T M q' + 1/2 q^T K q + U(delta), U the potential of the backlash correction of
eq. (29); input work = integral of (f_M(t) + f_creep) . q'; dissipation = integral of
q'^T (B - B_ad) q' (structure, couplings, mesh).
The integrals use Simpson's rule on the output grid, so the residual also measures how well
the output rate resolves the motion (about 1e-7 with the linear mesh and 1e-4 with the
backlash mesh at 10 kHz on the default data, 5e-8 at 100 kHz).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_simpson

from ..drive import dofs
from ..drive.creep import AdhesionLaw
from ..drive.gear import mesh_correction_potential
from ..drive.model import DriveModel


def energy_series(model: DriveModel, t: np.ndarray, q: np.ndarray, qd: np.ndarray, backlash: bool,
                  law: AdhesionLaw | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(E, input power, dissipated power) at the samples, as defined in the module docstring."""
    with np.errstate(over="ignore", invalid="ignore"):
        E = 0.5 * np.einsum("it,ij,jt->t", qd, model.M, qd) + 0.5 * np.einsum("it,ij,jt->t", q, model.K, q)
        if backlash:
            E = E + mesh_correction_potential(model.mesh.c_G @ q, model.mesh.k_G, model.mesh.u_G)
        power = model.torque(t) * (model.torque_shape @ qd)
        for ct in model.contacts:
            s = dofs.node_start(ct.node)
            f = ct.applied_forces(qd[s:s + 6], law)
            power = power + np.einsum("it,it->t", f, qd[s:s + 6])
        dissipated = np.einsum("it,ij,jt->t", qd, model.B - model.B_ad, qd)
    return E, power, dissipated


def energy_balance(model: DriveModel, t: np.ndarray, q: np.ndarray, qd: np.ndarray, backlash: bool,
                   law: AdhesionLaw | None = None) -> dict:
    """Relative residual of the energy balance and its terms at the end of the run.

    The creep forces count as external: their power f_creep . q' enters the input work, with
    the linearized law (eq. 22, ``law`` None) or the full mu(s, v) of eq. (18) (``law`` given);
    the dissipation is that of the structure, couplings and mesh, q'^T (B - B_ad) q'.
    """
    if t.size < 3:
        return {"energy_balance_residual": None}
    E, power, dissipated = energy_series(model, t, q, qd, backlash, law)
    W = cumulative_simpson(power, x=t, initial=0.0)
    D = cumulative_simpson(dissipated, x=t, initial=0.0)
    scale = max(np.abs(W).max(), np.abs(D).max(), np.ptp(E), 1e-300)
    res = (E - E[0]) - (W - D)
    return {"energy_balance_residual": float(np.abs(res).max() / scale),
            "input_work_J": float(W[-1]), "dissipated_J": float(D[-1]), "energy_change_J": float(E[-1] - E[0])}
