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

A block of n intervals [s0, s0 + L] is checked from its interval i on (0, or the interval after
a regime change) on the polynomial about s_i = s0 + i L / n in y = (s - s_i) / L, whose
coefficients are L^k times the Taylor shift of the piece's to s_i: delta, its rate and the
Hermite samples of those intervals at once are one product with rows of a matrix of n alone
(`_grid`).
"""
from __future__ import annotations

from math import comb
from typing import Callable

import numpy as np

from ..drive.gear import CONTACT, GAP, MeshEvent
from .. import cache
from .hermite import HERMITE_BASIS, outside


def _tables(K: int) -> tuple[np.ndarray, ...]:
    """Binomial coefficients and exponent tables of the Taylor shift and the gap-spring term (read-only)."""
    i = np.arange(K)
    binom = np.array([[comb(int(a), int(b)) if a >= b else 0 for a in i] for b in i], dtype=float)
    shift_pow = np.maximum(i[None, :] - i[:, None], 0)  # exponent i - j of the Taylor shift
    conv_index = (i[:, None] + i[None, :] + 1).ravel()  # exponent k + j + 1 of the gap-spring term
    out = (binom, shift_pow, conv_index)
    for a in out:
        a.setflags(write=False)
    return out


class Piece:
    """delta on the base interval from ``origin`` on, as a polynomial in x = s - origin (ascending coefficients)."""

    def __init__(self, coeffs: np.ndarray, origin: float, regime: int):
        self.c, self.origin, self.regime = coeffs, float(origin), regime

    def delta(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """delta and its rate per unit s at the points s (directly, from the powers of s - origin; the leaf itself
        uses `LeafSolver._evaluate`: this is the plain form the tests compare it with)."""
        X = np.vander(s - self.origin, self.c.size, increasing=True)
        return X @ self.c, X[:, :-1] @ (self.c[1:] * np.arange(1, self.c.size))


def _grid(n: int, K: int) -> np.ndarray:
    """(10 n + 2, K), rows of the coefficients of a polynomial in y: for each interval j = 0..n-1 of y in steps
    of 1 / n, delta at y_j = j / n, its rate per interval (1 / n per unit y) there, delta at the interval's end
    and its 7 Hermite samples from the values and rates at both ends (`hermite.HERMITE_BASIS`): the values
    `hermite.marked` tests; then delta and its rate at y_n. The first 10 m + 2 rows are the grid of the first
    m intervals (read-only)."""
    P = np.vander(np.arange(n + 1) / n, K, increasing=True)  # y_j^k
    D = np.zeros_like(P)
    D[:, 1:] = P[:, :-1] * (np.arange(1, K) / n)  # k y_j^(k-1) / n
    H = HERMITE_BASIS
    rows = np.empty((n, 10, K))
    rows[:, 0], rows[:, 1], rows[:, 2] = P[:-1], D[:-1], P[1:]
    rows[:, 3:] = (H[None, :, 0, None] * P[:-1, None] + H[None, :, 1, None] * D[:-1, None]
                   + H[None, :, 2, None] * P[1:, None] + H[None, :, 3, None] * D[1:, None])
    out = np.vstack([rows.reshape(10 * n, K), P[n:], D[n:]])
    out.setflags(write=False)
    return out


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
        self.binom, self.shift_pow, self.conv_index = cache.cached(
            "leaf_tables", cache.digest(K), lambda: _tables(K))
        self.powers = np.arange(K, dtype=float)  # (float exponents: the same powers, half the time of integers)
        self.grids: dict[int, np.ndarray] = {}

    def shift(self, c: np.ndarray, a: float, scale: float = 1.0) -> np.ndarray:
        """scale^k times the coefficients about x = a of the polynomial with coefficients c about 0.

        As (scale / a)^k sum_i binom(i, k) a^i c_i (vectors only) where the powers stay in range, else with the
        matrix of binom(i, k) a^(i - k)."""
        p = self.powers
        if a == 0.0:
            return c if scale == 1.0 else scale**p * c  # (c itself: callers do not write to the result)
        if 1e-6 * abs(scale) <= abs(a) <= 1e6 * abs(scale) and abs(a) >= 1e-6:
            return (scale / a) ** p * (self.binom @ (a**p * c))
        return scale**p * ((self.binom * (a**p)[self.shift_pow]) @ c)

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

    def _evaluate(self, piece: Piece, s0: float, n: int, length: float, i: int
                  ) -> tuple[np.ndarray, np.ndarray, list]:
        """delta and its rate times ``length`` at s0 + j length for j = i..n (index j - i), and the marked ones
        (by j) of the intervals i..n-1 (`hermite.marked`: delta at the end or a Hermite sample outside the
        piece's regime).

        On the piece's polynomial about s_i = s0 + i length, scaled to the block's length L = n length: from a
        point at or after the piece's origin on (i: the interval after the one of the origin, for a new piece),
        so that the shifted coefficients are those of the piece's own stretch; their rounding is then about
        K eps times sum_k |c_k| (s_i - origin + L)^k (a shift back to a block start before the origin cost up
        to 1e-9 of that for a polynomial of |A tau|_1 = 8)."""
        G = self.grids.get(n)
        if G is None:
            G = self.grids[n] = cache.cached("leaf_grid", cache.digest(n, self.K), lambda: _grid(n, self.K))
        m = n - i
        out = G[:10 * m + 2] @ self.shift(piece.c, s0 + i * length - piece.origin, n * length)
        d, v = out[0::10], out[1::10]
        tested = out[:10 * m].reshape(m, 10)[:, 2:]
        r, u = piece.regime, self.u_G
        # all of them inside the regime (a NaN makes the minimum and the maximum NaN, and the test fail)
        if r == CONTACT:
            inside = tested.min() >= 0.0
        elif r == GAP:
            inside = tested.max() < 0.0 and tested.min() >= -u
        else:
            hi = tested.max()
            inside = hi < -u and hi < 0.0
        if inside:  # nothing marked (most evaluations after a regime change)
            return d, v, []
        bad = outside(r, tested, u).any(axis=1)
        return d, v, (np.flatnonzero(bad) + i).tolist()

    def _block(self, level: int, s0: float) -> None:
        """Check the 2^q intervals of relative level level + q in [s0, s0 + 2^-level]; refine the marked ones."""
        rest = self.max_level - self.base - level
        # the remaining levels in near-equal blocks of at most CHUNK; none when the base interval is already
        # at h / 2^MAX_LEVEL or finer (stiff or heavily damped data: the base interval is the finest level)
        q = -(-rest // -(-rest // self.CHUNK)) if rest > 0 else 0
        n, length = 2**q, 2.0 ** -(level + q)
        i, marked, piece, first = 0, [], None, 0
        while i < n:
            if self.piece is not piece:  # (re)evaluate with the current regime (the intervals from i on count)
                piece, first = self.piece, i
                d, v, marked = self._evaluate(piece, s0, n, length, i)
            else:
                marked = [j for j in marked if j >= i]
            if not marked:
                return
            j = marked[0]
            if q == rest:  # the finest level
                r0, jj = piece.regime, j - first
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

    def _switch(self, s_e: float, r1: int) -> None:
        """Continue with regime r1 from s_e: the new delta polynomial and the correction E(1) of the state."""
        piece = self.piece
        r0 = piece.regime
        c = self.shift(piece.c, s_e - piece.origin)
        F0, F1 = self.flows(r0), self.flows(r1)
        sigma = 0.0 if F0 is F1 else (1.0 if r1 == GAP else -1.0)
        db = float(self.b_of(r1) - self.b_of(r0))
        new = c.copy()
        K = self.K
        pw = (1.0 - s_e) ** self.powers  # x^k at the interval's end, x = 1 - s_e
        if db:
            new += db * F1.ell_B
            self.corr += db * (F1.B.T @ pw)
        if sigma:
            # the coefficient of x^m: sum over k + j + 1 = m of ell^T U_k B(k + 1, j + 1) c_j
            new += sigma * np.bincount(self.conv_index, weights=((F1.ell_U[:, None] * self.beta) * c[None, :]).ravel(),
                                       minlength=2 * K + 1)[:K]
            # E(1): sum_k U_k x^(k + 1) sum_j B(k + 1, j + 1) c_j x^j
            self.corr += sigma * (F1.U.T @ (pw * (1.0 - s_e) * (self.beta @ (c * pw))))
        self.piece = Piece(new, s_e, r1)
