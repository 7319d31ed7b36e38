"""Transition matrices of one regime flow: expm(A h / 2^l) at the dyadic levels l of a step h.

The augmented modal state (see `exact.py`) ends with two constants, 1 and the back-flank flag
b; A's last column is the back-flank load -k_G u_G V^T c, so one matrix serves contact
(b = 0) and back flank (b = 1), and a second one the gap. A flow holds

- the base level L, the first with |A h / 2^L|_1 <= LEAF_NORM, where expm is evaluated
  (`expm.expm`: a Taylor polynomial with its own scaling; the gap's from the contact's polynomial,
  `base_matrices`), and the levels L-1, ..., 0 (the step h) and below (steps 2^p h) by squaring,
  as in scaling and squaring;
- the Taylor data of the base interval tau = h / 2^L, for the event search inside it:
  rows ell^T (A tau)^k / k! (delta = ell^T Z as a polynomial of the fraction s of tau) and
  columns (A tau)^k v / k! for v = u tau (the mesh spring, A_gap - A_contact = u ell^T) and
  v = e_b (the back-flank load), which carry the state across a regime change.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import lgamma
from typing import Callable

import numpy as np

from .expm import expm, expm_and_update

LEAF_NORM = 8.0  # |A tau|_1 of the base level: its Taylor series lose about two digits to cancellation
TAYLOR_TOL = 1e-18  # the Taylor data end where (|A tau|_1)^k / k! falls below this


@dataclass(frozen=True)
class ModalPattern:
    """The zero pattern of the regime matrices in the state [S x, x', z1, z2, 1, b] (n modes): the first n rows
    are [0, diag(S), 0] (x' = S^-1 (S x)'), and the last four rows, of the generator and the constants, have
    no entries in the first 2 n columns. Products that skip the zero blocks: half the work of a full product."""

    n: int

    def holds(self, X: np.ndarray) -> bool:
        """Whether X has the pattern (exact zeros where it has none)."""
        n = self.n
        if X.shape != (2 * n + 4, 2 * n + 4):
            return False
        top = X[:n].copy()
        top[:, n:2 * n] -= np.diag(np.diag(X[:n, n:2 * n]))
        return not np.any(top) and not np.any(X[2 * n:, :2 * n])

    def times(self, Y: np.ndarray, X: np.ndarray, out: np.ndarray) -> None:
        """out = Y @ X (Y dense)."""
        n = self.n
        np.matmul(Y[:, n:2 * n], X[n:2 * n], out=out)
        out[:, n:2 * n] += Y[:, :n] * np.diag(X[:n, n:2 * n])
        out[:, 2 * n:] += Y[:, 2 * n:] @ X[2 * n:, 2 * n:]


def _scaled(A: np.ndarray, tau: float, n: int | None) -> tuple[np.ndarray, Callable | None]:
    """(A tau, the product Y -> Y @ A tau of its `ModalPattern` or None: A lacks the pattern or n is None)."""
    X = A * tau
    if n is None or not ModalPattern(n).holds(A):
        return X, None
    pattern = ModalPattern(n)
    return X, lambda Y, out: pattern.times(Y, X, out)


def base_matrices(A: np.ndarray, u: np.ndarray, ell: np.ndarray, tau: float, n: int | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(expm(A tau), expm((A + u ell^T) tau)): the contact's and the gap's matrices of the base level, the second
    from the first's Taylor polynomial (`expm.expm_and_update`: matrix-vector products instead of its own
    polynomial; where the gap's norm needs another degree, its own exponential as a `Flow` of it computes it);
    the first bit for bit as a `Flow` of A computes it."""
    X, times_X = _scaled(A, tau, n)
    return expm_and_update(X, u * tau, ell, times_X, lambda: expm(*_scaled(A + np.outer(u, ell), tau, n)))


def base_level(norm: float, h: float) -> int:
    """The first dyadic level L >= 0 with norm h / 2^L <= LEAF_NORM."""
    level = max(0, int(np.ceil(np.log2(max(norm * h / LEAF_NORM, 1.0)))))
    while norm * h / 2.0**level > LEAF_NORM:
        level += 1
    return level


def taylor_terms(norm_tau: float) -> int:
    """The number of Taylor terms k = 0..K-1 after which x^k / k! < TAYLOR_TOL for x = norm_tau."""
    k, term = 0, 1.0
    while term >= TAYLOR_TOL or k <= norm_tau:
        k += 1
        term *= norm_tau / k
    return k + 1


class Flow:
    """expm(A h / 2^l), cached per level, and the Taylor data of the base level."""

    def __init__(self, A: np.ndarray, h: float, level: int, ell: np.ndarray, u: np.ndarray, e_b: np.ndarray,
                 terms: int, n: int | None = None, base_matrix: np.ndarray | None = None):
        """n: the number of modes of A's `ModalPattern`, whose products skip its zero blocks (when A has it);
        base_matrix: expm(A h / 2^level) computed by the caller (`base_matrices`), else here."""
        self.A, self.h, self.base = A, float(h), int(level)
        self.tau = self.h / 2.0**self.base
        if base_matrix is None:
            base_matrix = expm(*_scaled(A, self.tau, n))
        self.levels: dict[int, np.ndarray] = {self.base: base_matrix}
        for lev in range(self.base - 1, -1, -1):
            self.levels[lev] = self.levels[lev + 1] @ self.levels[lev + 1]
        K = terms
        rows, cols = [ell], [np.column_stack([u * self.tau, e_b])]
        for k in range(1, K):  # (with the pattern's products no faster: vector products, their calls dominate)
            rows.append((rows[-1] @ A) * (self.tau / k))
            cols.append((A @ cols[-1]) * (self.tau / k))
        self.T = np.array(rows)  # (K, N): delta(s) = sum_k (T_k . Z) s^k on the base interval
        self.U = np.array([c[:, 0] for c in cols])  # (K, N): (A tau)^k u tau / k!
        self.B = np.array([c[:, 1] for c in cols])  # (K, N): (A tau)^k e_b / k!
        self.ell_U, self.ell_B = self.U @ ell, self.B @ ell
        self._rows: dict[int, np.ndarray] = {}

    @property
    def terms(self) -> int:
        return self.T.shape[0]

    def matrix(self, level: int) -> np.ndarray:
        """expm(A h / 2^level) for level <= base (level < 0: steps 2^-level h)."""
        if level not in self.levels:
            if level > self.base:
                raise ValueError(f"level {level}: below the base level {self.base} there are no matrices")
            finer = self.matrix(level + 1)
            self.levels[level] = finer @ finer
        return self.levels[level]

    def rows(self, level: int, q: int, ell: np.ndarray, ell_dot: np.ndarray) -> np.ndarray:
        """(2^(q+1), N): ell^T Phi^j and ell_dot^T Phi^j interleaved, j = 1..2^q, Phi = expm(A h / 2^level).

        By doubling: the rows of j + 2^i are those of j times Phi^(2^i), the matrix of level - i.
        """
        if (level, q) not in self._rows:
            R0 = np.vstack([ell, ell_dot])
            R = R0
            for i in range(q):
                R = np.vstack([R, R @ self.matrix(level - i)])
            self._rows[(level, q)] = np.vstack([R[2:], R0 @ self.matrix(level - q)])
        return self._rows[(level, q)]


def beta_table(K: int) -> np.ndarray:
    """B[k, j] = k! j! / (k + j + 1)! (the Beta function B(k + 1, j + 1)) for k, j < K."""
    k = np.arange(K)
    lg = np.array([lgamma(x + 1.0) for x in range(2 * K + 1)])
    return np.exp(lg[k][:, None] + lg[k][None, :] - lg[k[:, None] + k[None, :] + 1])
