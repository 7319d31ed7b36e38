"""Small Exudyn helpers of the build: sparse matrices, zero Jacobians, keeping user functions alive."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def exudyn_modules():
    import exudyn as exu
    import exudyn.itemInterface as eii

    return exu, eii


def csr(A: np.ndarray):
    """A sparse copy of A without its explicit zeros."""
    return sp.csr_matrix(np.where(np.abs(A) > 0, A, 0.0))


def zero_jacobian(n: int, sparse: bool):
    """A jacobianUserFunction returning zeros: Exudyn then adds the element's K and D analytically
    (without one the Jacobian of an ObjectGenericODE2 is numerical, 97 % of the run time)."""
    exu, _ = exudyn_modules()
    if sparse:
        Z = exu.MatrixContainer()
        Z.Initialize(n, n, False)  # an empty sparse n x n matrix
    else:
        Z = np.zeros((n, n))

    def jac(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        return Z

    return jac


def keep_alive(mbs, obj) -> None:
    """Symbolic user functions must outlive the run: keep them with the system."""
    mbs.variables.setdefault("exudyn_drive_user_functions", []).append(obj)
