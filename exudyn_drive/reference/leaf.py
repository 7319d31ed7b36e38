"""Mesh events inside one base-level interval, on polynomials of delta alone.

On the base interval [t0, t0 + tau] (fraction s in [0, 1]) a regime's state is
expm(A s tau) Z_a, a power series in s; delta = ell^T Z is the polynomial with the
coefficients T Z_a (`transition.Flow.T`). The interval's halves, quarters, ... down to
h / 2^MAX_LEVEL are checked on it as the coarser intervals are checked on the states.

At a regime change at s_e the state continues as Y = X + E, with X the old regime's state
continued past s_e and E' = A_new E + (A_new - A_old) X, E(s_e) = db e_b (db the change of the
back-flank flag). A_gap - A_contact = u ell^T, so (A_new - A_old) X = sigma u delta_X, sigma = +1
into the gap, -1 out of it, and

    E(s_e + x) = db sum_k B_k x^k + sigma sum_k U_k sum_j c_j B(k + 1, j + 1) x^(k + j + 1),

with c_j the coefficients of delta_X about s_e and B_k, U_k the flow's Taylor columns. The
new delta is delta_X + ell^T E, again a polynomial; the state at the interval's end is the old
regime's expm(A tau) Z_a plus the E(1) of every regime change in the interval.
"""
from __future__ import annotations

from math import comb
from typing import Callable

import numpy as np

from ..drive.gear import CONTACT, GAP, MeshEvent
from .. import cache
from .hermite import marked


def _tables(K: int) -> tuple[np.ndarray, ...]:
    """Binomial coefficients and exponent tables of the Taylor shift and the gap-spring term (read-only)."""
    i = np.arange(K)
    binom = np.array([[comb(int(a), int(b)) if a >= b else 0 for a in i] for b in i], dtype=float)
    shift_pow = np.maximum(i[None, :] - i[:, None], 0)  # exponent i - j of the Taylor shift
    conv_pow = i[:, None] + i[None, :] + 1  # exponent k + j + 1 of the gap-spring term
    out = (binom, shift_pow, conv_pow, conv_pow.ravel())
    for a in out:
        a.setflags(write=False)
    return out


class Piece:
    """delta on the base interval from ``origin`` on, as a polynomial in x = s - origin (ascending coefficients)."""

    def __init__(self, coeffs: np.ndarray, origin: float, regime: int):
        self.c, self.origin, self.regime = coeffs, float(origin), regime
        self.dc = coeffs[1:] * np.arange(1, coeffs.size)

    def delta(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """delta and its rate per unit s at the points s."""
        X = np.vander(s - self.origin, self.c.size, increasing=True)
        return X @ self.c, X[:, :-1] @ self.dc


class LeafSolver:
    """The event search of a marked base interval; shared tables for one propagator.

    The halves of the interval are checked in blocks of CHUNK levels at once: the 2^CHUNK
    intervals of the block's finest level are checked together, and the marked ones (in time
    order) are refined by the next block, down to h / 2^MAX_LEVEL.
    """

    CHUNK = 7

    def __init__(self, K: int, beta: np.ndarray, check: Callable, hermite_root: Callable, u_G: float,
                 base: int, max_level: int):
        self.K, self.beta, self.check, self.hermite_root = K, beta, check, hermite_root
        self.u_G, self.base, self.max_level = u_G, base, max_level
        self.binom, self.shift_pow, self.conv_pow, self.conv_index = cache.cached(
            "leaf_tables", cache.digest(K), lambda: _tables(K))

    def shift(self, c: np.ndarray, a: float) -> np.ndarray:
        """Coefficients about x = a of the polynomial with coefficients c about 0."""
        return (self.binom * (a ** np.arange(self.K))[self.shift_pow]) @ c

    def solve(self, flows: Callable, b_of: Callable, Z_a: np.ndarray, Z_end_old: np.ndarray, r: int,
              t0: float, tau: float, events: list) -> tuple[np.ndarray, int]:
        """State and regime at the end of the marked base interval [t0, t0 + tau] that starts at Z_a in regime r.

        flows(r): the flow of regime r; b_of(r): its back-flank flag; Z_end_old = expm(A_r tau) Z_a.
        """
        self.piece = Piece(flows(r).T @ Z_a, 0.0, r)
        self.corr = np.zeros_like(Z_a)
        self.flows, self.b_of, self.t0, self.tau, self.events = flows, b_of, t0, tau, events
        self._block(0, 0.0)
        return Z_end_old + self.corr, self.piece.regime

    def _block(self, level: int, s0: float) -> None:
        """Check the 2^q intervals of relative level level + q in [s0, s0 + 2^-level]; refine the marked ones."""
        rest = self.max_level - self.base - level
        # the remaining levels in near-equal blocks of at most CHUNK; none when the base interval is already
        # at h / 2^MAX_LEVEL or finer (stiff or heavily damped data: the base interval is the finest level)
        q = -(-rest // -(-rest // self.CHUNK)) if rest > 0 else 0
        n, length = 2**q, 2.0 ** -(level + q)
        i, marked, piece = 0, None, None
        while i < n:
            if self.piece is not piece:  # (re)evaluate from interval i on with the current regime
                piece = self.piece
                s = s0 + np.arange(i, n + 1) * length
                d, v = piece.delta(s)
                v = v * length
                marked = [i + j for j in self._marked(piece.regime, d, v)]
                offset = i
            marked = [j for j in marked if j >= i]
            if not marked:
                return
            j = marked[0]
            if q == rest:  # the finest level
                r0, jj = piece.regime, j - offset
                d0, v0, d1, v1 = float(d[jj]), float(v[jj]), float(d[jj + 1]), float(v[jj + 1])
                r1 = self.check(r0, d0, v0, d1, v1)[1]
                if r1 != r0:  # else a crossing and return inside h / 2^MAX_LEVEL: a graze, below resolution
                    thr = 0.0 if GAP in (r0, r1) and CONTACT in (r0, r1) else -self.u_G
                    s_e = s0 + (j + self.hermite_root(d0, v0, d1, v1, thr)) * length
                    self.events.append(MeshEvent(self.t0 + s_e * self.tau, r0, r1))
                    self._switch(s_e, r1)  # old regime up to the root, new regime after it
            else:
                self._block(level + q, s0 + j * length)
            i = j + 1

    def _marked(self, r: int, d: np.ndarray, v: np.ndarray) -> list[int]:

        return np.flatnonzero(marked(r, d, v, self.u_G)).tolist()

    def _switch(self, s_e: float, r1: int) -> None:
        """Continue with regime r1 from s_e: the new delta polynomial and the correction E(1) of the state."""
        piece = self.piece
        r0 = piece.regime
        c = self.shift(piece.c, s_e - piece.origin)
        F0, F1 = self.flows(r0), self.flows(r1)
        sigma = 0.0 if F0 is F1 else (1.0 if r1 == GAP else -1.0)
        db = float(self.b_of(r1) - self.b_of(r0))
        new = c.copy()
        x1 = 1.0 - s_e
        pw = x1 ** np.arange(2 * self.K + 1)
        if db:
            new += db * F1.ell_B
            self.corr += db * (F1.B.T @ pw[:self.K])
        if sigma:
            beta_c = self.beta * c[None, :]
            new += sigma * np.bincount(self.conv_index, weights=(F1.ell_U[:, None] * beta_c).ravel(),
                                       minlength=2 * self.K + 1)[:self.K]
            self.corr += sigma * (F1.U.T @ (beta_c * pw[self.conv_pow]).sum(axis=1))
        self.piece = Piece(new, s_e, r1)
