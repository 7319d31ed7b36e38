"""Complex modes of a spinning rotor, M q'' + (D + Omega G) q' + K q = 0, with their whirl directions.

Works on plain matrices, so the same routine serves a single shaft (:meth:`Shaft.modes`) and any
other rotor model: give M, D, G (unit spin), K at the speed and the index pairs (v, w) of the
nodes whose orbits decide the whirl.

Orbit of a node in mode q = Re(x e^{lambda t}) with amplitudes a (v) and b (w): an ellipse, the
ratio of its semi-axes kappa = +-minor/major, ``+`` when it turns from +y towards +z (with the
spin about +x: forward), ``-`` backward (as ROSS's "kappa").  A mode is *forward* when every
node that moves (amplitude > 1e-3 of the largest orbit) whirls forward (kappa > 1e-3),
*backward* when all whirl backward, *mixed* otherwise (nodes turning both ways, or straight-line
orbits); *none* when it has no lateral motion (torsion, axial).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla

ORBIT_AMPLITUDE_TOL = 1e-3   # nodes with a smaller orbit (relative to the largest) do not vote
KAPPA_TOL = 1e-3             # |kappa| below this: a straight-line orbit
_DEGENERATE_TOL = 1e-7       # relative distance below which two eigenvalues are one double eigenvalue


def complex_modes(M: np.ndarray, C: np.ndarray, K: np.ndarray, rigid_tol: float = 1e-7
                  ) -> tuple[np.ndarray, np.ndarray]:
    """All 2 n eigenvalues lambda and displacement shapes (columns) of M q'' + C q' + K q = 0.

    Solved in the undamped modal basis of the symmetric part of K with the scaled state
    [S y, y'], S = diag(omega_i) (omega_i floored at ``rigid_tol`` times the largest), so that
    the state matrix has the norm of the largest eigenfrequency instead of that of M^-1 K.
    Exact for any C and a non-symmetric K (the basis is only a change of coordinates).
    """
    n = M.shape[0]
    w2, V = sla.eigh(0.5 * (K + K.T), M)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    s = np.maximum(omega, rigid_tol * max(float(omega.max()), 1.0))
    Kn = V.T @ K @ V
    Cn = V.T @ C @ V
    A = np.block([[np.zeros((n, n)), np.diag(s)], [-Kn / s[None, :], -Cn]])
    lam, Z = sla.eig(A)
    shapes = V @ (Z[:n, :] / s[:, None])
    return lam, shapes


def orbit_kappa(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Signed minor/major axis ratio of the orbits Re((a, b) e^{i w t}); > 0 forward (+y towards +z)."""
    p = np.abs(a) ** 2 + np.abs(b) ** 2
    d = np.abs(a * a + b * b)
    sign = np.sign(-np.imag(np.conj(a) * b))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.sqrt(np.clip(p - d, 0.0, None) / (p + d))
    return np.where(p > 0.0, sign * ratio, 0.0)


def classify_whirl(kappa: np.ndarray, amplitude: np.ndarray, lateral_share: float) -> str:
    """'forward', 'backward', 'mixed' or 'none' from the nodes' kappa and orbit sizes."""
    if lateral_share < 1e-6 or amplitude.size == 0 or amplitude.max() == 0.0:
        return "none"
    voting = kappa[amplitude > ORBIT_AMPLITUDE_TOL * amplitude.max()]
    if np.all(voting > KAPPA_TOL):
        return "forward"
    if np.all(voting < -KAPPA_TOL):
        return "backward"
    return "mixed"


@dataclass(frozen=True)
class Modes:
    """Oscillatory modes at one spin speed, ascending damped natural frequency.

    eigenvalues: lambda (1/s), Im > 0, one per conjugate pair; shapes: complex displacement
    shapes (columns), largest entry 1; kappa: (n_orbits, n_modes) orbit parameter of each node in
    ``orbit_nodes``; whirl: per mode; kinds: the coordinate group holding > 90 % of the modal
    kinetic energy ("coupled" if none); n_rigid: eigenvalues dropped as rigid-body (|lambda| ~ 0);
    n_overdamped: real, non-zero eigenvalues dropped.
    """

    speed: float
    eigenvalues: np.ndarray
    shapes: np.ndarray
    kappa: np.ndarray
    orbit_nodes: tuple[int, ...]
    whirl: tuple[str, ...]
    kinds: tuple[str, ...]
    n_rigid: int
    n_overdamped: int

    @property
    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies |lambda| (rad/s)."""
        return np.abs(self.eigenvalues)

    @property
    def damped_frequencies(self) -> np.ndarray:
        """Damped natural frequencies Im lambda (rad/s)."""
        return self.eigenvalues.imag

    @property
    def damping_ratios(self) -> np.ndarray:
        return -self.eigenvalues.real / np.abs(self.eigenvalues)

    @property
    def log_decrements(self) -> np.ndarray:
        return -2.0 * np.pi * self.eigenvalues.real / self.eigenvalues.imag

    def __len__(self) -> int:
        return len(self.eigenvalues)

    def select(self, keep: Sequence[int] | np.ndarray) -> "Modes":
        """The modes with the given indices (or boolean mask), in that order."""
        idx = np.arange(len(self))[np.asarray(keep)]
        return Modes(self.speed, self.eigenvalues[idx], self.shapes[:, idx], self.kappa[:, idx],
                     self.orbit_nodes, tuple(self.whirl[i] for i in idx), tuple(self.kinds[i] for i in idx),
                     self.n_rigid, self.n_overdamped)


def _whirl_form(n: int, pairs: Sequence[tuple[int, int]]) -> np.ndarray:
    """Hermitian S with x^H S x = sum over the pairs of -Im(conj(a) b) (orbit direction)."""
    S = np.zeros((n, n), dtype=complex)
    for iv, iw in pairs:
        S[iv, iw] += 0.5j
        S[iw, iv] -= 0.5j
    return S


def _circular_basis(lam: np.ndarray, X: np.ndarray, S: np.ndarray) -> np.ndarray:
    """In each cluster of equal eigenvalues (isotropic rotor at rest), turn the eigenvectors into
    the combinations of extreme whirl (forward and backward circular orbits)."""
    X = X.copy()
    i = 0
    while i < len(lam):
        j = i + 1
        while j < len(lam) and abs(lam[j] - lam[i]) <= _DEGENERATE_TOL * abs(lam[i]):
            j += 1
        if j - i > 1:
            Xc = X[:, i:j]
            _, c = sla.eigh(Xc.conj().T @ S @ Xc, Xc.conj().T @ Xc)
            X[:, i:j] = Xc @ c   # the most backward first, as at a small spin
        i = j
    return X


def _normalise(X: np.ndarray) -> np.ndarray:
    """Each column scaled so that its largest entry is 1 (real)."""
    k = np.argmax(np.abs(X), axis=0)
    return X / X[k, np.arange(X.shape[1])][None, :]


def rotor_modes(M: np.ndarray, D: np.ndarray, G: np.ndarray, K: np.ndarray, speed: float,
                whirl_pairs: Sequence[tuple[int, int]] = (), groups: Sequence[str] | None = None,
                orbit_nodes: Sequence[int] | None = None, rigid_tol: float = 1e-7) -> Modes:
    """Oscillatory modes of M q'' + (D + speed G) q' + K q = 0 (coordinates as in the matrices).

    whirl_pairs: (index of v, index of w) of each node whose orbit takes part in the whirl
    classification; groups: a label per coordinate (e.g. "lateral", "axial", "torsion") for
    ``Modes.kinds``; orbit_nodes: a label per pair (default 0, 1, ...).  Eigenvalues with
    |lambda| < rigid_tol times the largest are rigid-body modes and are left out, and so are the
    real ones (overdamped).
    """
    lam, X = complex_modes(M, D + speed * G, K, rigid_tol)
    scale = float(np.abs(lam).max()) if lam.size else 1.0
    rigid = np.abs(lam) < rigid_tol * scale
    oscillatory = (~rigid) & (lam.imag > 1e-9 * np.abs(lam))
    n_overdamped = int(np.sum((~rigid) & (np.abs(lam.imag) <= 1e-9 * np.abs(lam))))
    idx = np.flatnonzero(oscillatory)
    idx = idx[np.argsort(lam.imag[idx], kind="stable")]
    lam, X = lam[idx], X[:, idx]
    pairs = tuple((int(a), int(b)) for a, b in whirl_pairs)
    if pairs:
        X = _circular_basis(lam, X, _whirl_form(M.shape[0], pairs))
    X = _normalise(X) if X.shape[1] else X
    iv = np.array([p[0] for p in pairs], dtype=int)
    iw = np.array([p[1] for p in pairs], dtype=int)
    kappa = orbit_kappa(X[iv, :], X[iw, :]) if pairs else np.zeros((0, X.shape[1]))
    amp = np.sqrt(np.abs(X[iv, :]) ** 2 + np.abs(X[iw, :]) ** 2) if pairs else np.zeros((0, X.shape[1]))
    energy = np.real(np.conj(X) * (M @ X))
    energy = np.clip(energy, 0.0, None)
    total = energy.sum(axis=0)
    lateral = np.zeros(M.shape[0], dtype=bool)
    lateral[iv] = lateral[iw] = True
    safe = np.where(total > 0.0, total, 1.0)
    share = np.where(total > 0.0, energy[lateral, :].sum(axis=0) / safe, 0.0)
    whirl = [classify_whirl(kappa[:, k], amp[:, k], float(share[k])) for k in range(X.shape[1])]
    kinds = _kinds(energy, total, groups)
    nodes = tuple(range(len(pairs))) if orbit_nodes is None else tuple(int(n) for n in orbit_nodes)
    return Modes(float(speed), lam, X, kappa, nodes, tuple(whirl), tuple(kinds),
                 int(np.sum(rigid)), n_overdamped)


def _kinds(energy: np.ndarray, total: np.ndarray, groups: Sequence[str] | None) -> list[str]:
    """Per mode: the group holding > 90 % of the kinetic energy, else "coupled" ("" without groups)."""
    if groups is None:
        return [""] * energy.shape[1]
    names = sorted(set(groups))
    onehot = np.array([[g == name for name in names] for g in groups], dtype=float)
    shares = energy.T @ onehot                      # (n_modes, n_groups)
    best = np.argmax(shares, axis=1)
    return [names[b] if total[k] > 0 and shares[k, b] > 0.9 * total[k] else "coupled"
            for k, b in enumerate(best)]


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion |a_i^H b_j|^2 / (|a_i|^2 |b_j|^2) between the columns of a and b."""
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return num / np.where(den > 0.0, den, 1.0)
