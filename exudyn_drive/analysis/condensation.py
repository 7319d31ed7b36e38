"""Modal condensation, eq. (36)-(38), and the average relative error of eq. (39).

The master modes are the m lowest undamped modes of eq. (37), M-orthonormal, the rigid-body
mode (rolling of the drive chain) always included. The backlash term enters eq. (38) through
the modal projection V^T c_G of the mesh vector.
"""
from __future__ import annotations

import hashlib

import numpy as np
import scipy.linalg as sl

from ..drive import dofs
from ..drive.model import DriveModel
from ..errors import DriveInputError

_MODES_CACHE: dict[bytes, np.ndarray] = {}


def master_modes(model: DriveModel, m: int) -> np.ndarray:
    """^mV of eq. (36): the m lowest modes of eq. (37), with V^T M V = E.

    K and M do not depend on the operating point (the creep enters B only), so the modes of
    one drive are computed once and reused by every run of a sweep in the process.
    """
    if not 1 <= m <= dofs.N_DOF:
        raise DriveInputError(f"modes m = {m}: expected 1 <= m <= {dofs.N_DOF}")
    key = _digest(model.K, model.M)
    if key not in _MODES_CACHE:
        if len(_MODES_CACHE) > 32:
            _MODES_CACHE.clear()
        _MODES_CACHE[key] = sl.eigh(model.K, model.M)[1]  # all modes: faster than a subset here
    return _MODES_CACHE[key][:, :m].copy()


def _digest(*arrays: np.ndarray) -> bytes:
    """SHA-1 of the arrays' shapes and bytes (hashed in place, not copied)."""
    h = hashlib.sha1()
    for x in arrays:
        a = np.ascontiguousarray(x, dtype=float)
        h.update(repr(a.shape).encode())
        h.update(a.reshape(-1).view(np.uint8))
    return h.digest()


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
