"""Modal condensation, eq. (36)-(38), and the average relative error of eq. (39).

The master modes are the m lowest undamped modes of eq. (37), M-orthonormal, the rigid-body
mode (rolling of the drive chain) always included. The backlash term enters eq. (38) through
the modal projection V^T c_G of the mesh vector.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sl

from .. import cache
from ..drive import dofs
from ..drive.model import DriveModel
from ..errors import DriveInputError


def master_modes(model: DriveModel, m: int) -> np.ndarray:
    """^mV of eq. (36): the m lowest modes of eq. (37), with V^T M V = E.

    K and M do not depend on the operating point (the creep enters B only), so the modes of
    one drive are computed once and reused by every run of a sweep in the process.
    """
    if not 1 <= m <= dofs.N_DOF:
        raise DriveInputError(f"modes m = {m}: expected 1 <= m <= {dofs.N_DOF}")
    V = cache.cached("master_modes", cache.digest(model.K, model.M), lambda: _all_modes(model.K, model.M))
    return V[:, :m].copy()


def _all_modes(K: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Every undamped mode of (K, M), M-orthonormal, read-only (shared); all: faster than a subset here."""
    V = sl.eigh(K, M)[1]
    V.setflags(write=False)
    return V


def error_39(q: np.ndarray, q_m: np.ndarray, floor: float = 1e-3) -> dict[str, float]:
    """Average relative error Delta_{m,J} of eq. (39) between the full q and condensed q_m (n x J).

    ``paper``: eq. (39) as printed, the mean of |q_i(t_j) - q_i^m(t_j)| / |q_i(t_j)| over the samples
    where |q_i(t_j)| exceeds ``floor`` times the peak of |q_i| (so divided by their number rather
    than nJ: the printed form divides by zero at every zero crossing of an oscillating coordinate).
    ``peak``: the same sum with |q_i(t_j)| replaced by max_j |q_i(t_j)|, defined everywhere.
    """
    diff = np.abs(q - q_m)
    peak = np.abs(q).max(axis=1, keepdims=True)
    rows = peak[:, 0] > 0
    diff, qa, peak = diff[rows], np.abs(q[rows]), peak[rows]
    use = qa > floor * peak
    paper = float(np.sum(np.where(use, diff / np.where(use, qa, 1.0), 0.0)) / use.sum())
    return {"paper": paper, "peak": float(np.mean(diff / peak))}
