"""The matrix exponential by scaling and squaring of a Taylor polynomial, in numpy products only.

expm(X) = T_m(X / 2^s)^(2^s), with T_m the Taylor polynomial of degree m, evaluated by the
Paterson-Stockmeyer scheme (powers X^2..X^q, then Horner in X^q: q - 1 + m / q - 1 products).
theta_m is the backward-error bound of Al-Mohy and Higham (SIAM J. Sci. Comput. 33 (2011) 488,
sec. 3): for |X|_1 <= theta_m, T_m(X) = expm(X + E) with |E|_1 <= 2^-53 |X|_1,
from the power series of log(exp(-x) T_m(x)) (`backward_error_theta` computes it; a test
recomputes the table). The fewest squarings come first, then the fewest products: up to
|X|_1 = theta_48 = 8.02 no squaring at all (the exact propagator's base level has |X|_1 <= 8). The
trace shift comes before (`expm`).

Why squarings first: measured on the full drive's regime matrices (|X|_1 = 6.08), against the
exponential in extended precision rounded to double, the event times of the 0.2 s backlash run
moved by 3e-14 s with no squaring (degree 42) and by scipy's Pade approximant (one squaring),
by 9e-14 s with one squaring (degree 30), and by 7e-13 to 1.2e-12 s with two or three (degrees
16 to 30, 9 or 10 products): the errors of squaring are of the same size in norm, but the
hammering gear amplifies them.

Why not `scipy.linalg.expm`: for the 378 x 378 regime matrices it takes as long as 15 matrix
products (its norm estimates and the Pade denominator's solve), and it holds the interpreter lock
in part. This one takes 11 products there (its powers cheaper: `transition.ModalPattern`), and
the gap regime's, a rank-one change of the contact's matrix, costs matrix-vector products and
one product of rank m (`expm_and_update`: 4 ms against 52 ms for the full drive; for small
systems about as much as its own exponential, 1.1 against 1.0 ms at 84 states).
"""
from __future__ import annotations

from fractions import Fraction
from math import ceil, factorial, log2
from typing import Callable

import numpy as np

# (degree m, block q, theta_m): theta_m from `backward_error_theta(m)`; where the published tables list the degree
# (Higham and Al-Mohy, Acta Numerica 19 (2010) 159, Table A.3; Al-Mohy and Higham 2011, Table 3.1) they agree
# to the digits printed there (0.300, 1.44, 2.43, 3.54 at m = 12, 20, 25, 30), except m = 16: 0.7803 here,
# 0.781 there (0.09 %, on the safe side)
TAYLOR_DEGREES = ((12, 3, 0.299615891381158), (16, 4, 0.7802874256626574), (20, 5, 1.4382525968043367),
                  (25, 5, 2.428582524442826), (30, 6, 3.539666348743689), (36, 6, 4.972915626191981),
                  (42, 6, 6.4756827360799845), (48, 6, 8.02359472893998))


def column_norm(A: np.ndarray) -> float:
    """|A|_1, the largest column sum of absolute values (0 for an empty matrix)."""
    return float(np.abs(A).sum(axis=0).max()) if A.size else 0.0


def products(m: int, q: int) -> int:
    """Matrix products of the Paterson-Stockmeyer evaluation of degree m in blocks of q (q divides m)."""
    return q - 1 + m // q - 1


def choose_degree(norm: float) -> tuple[int, int, int]:
    """(m, q, s) for |X|_1 = norm: the fewest squarings s, then the fewest products."""
    best = None
    for m, q, theta in TAYLOR_DEGREES:
        s = ceil(log2(norm / theta)) if norm > theta else 0
        cost = (s, products(m, q))
        if best is None or cost < best[0]:
            best = (cost, (m, q, s))
    return best[1]


def taylor(X: np.ndarray, m: int, q: int, times_X: Callable | None = None) -> np.ndarray:
    """T_m(X) = sum_k X^k / k!, k <= m, by Paterson-Stockmeyer: Horner in X^q over blocks of q terms,
    B_i = sum_{j < q} X^j / (i q + j)!, all blocks at once as one product of coefficients and powers.
    times_X(Y, out): out = Y @ X (for the powers), e.g. a product that skips X's zero blocks."""
    n, L = X.shape[0], m // q
    powers = np.empty((q, n, n))  # X^1..X^q
    powers[0] = X
    for j in range(1, q):
        if times_X is None:
            np.matmul(powers[j - 1], X, out=powers[j])
        else:
            times_X(powers[j - 1], powers[j])
    coeff = np.array([[1.0 / factorial(i * q + j) for j in range(1, q)] for i in range(L)])
    blocks = (coeff @ powers[:q - 1].reshape(q - 1, n * n)).reshape(L, n, n)
    for i in range(L):
        blocks[i].flat[::n + 1] += 1.0 / factorial(i * q)
    R = blocks[L - 1] + powers[q - 1] / factorial(m)
    for i in range(L - 2, -1, -1):
        R = powers[q - 1] @ R
        R += blocks[i]
    return R


def _plan(X: np.ndarray) -> tuple[np.ndarray, float, float, int, int, int]:
    """(Y, e^mu, mu, m, q, s) of `expm`: the shifted matrix Y = X - mu I (mu = 0 where the shift does not lower
    the norm), the degree m of the Taylor polynomial, its block q and the squarings s."""
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    norm = column_norm(X)
    if not np.isfinite(norm):
        raise ValueError("expm: the matrix has entries that are not finite")
    mu = float(np.trace(X)) / n if n else 0.0
    factor, shift = 1.0, 0.0
    if mu:
        shifted = X - mu * np.eye(n)
        norm_shifted = column_norm(shifted)
        if norm_shifted < norm:
            X, norm, factor, shift = shifted, norm_shifted, float(np.exp(mu)), mu
    return (X, factor, shift, *choose_degree(norm))


def _scaled_product(times_X: Callable | None, shift: float, s: int) -> Callable | None:
    """out = Y @ (X - shift I) / 2^s from times_X(Y, out) = Y @ X (None: None)."""
    if times_X is None:
        return None
    scale = 2.0**-s

    def product(Y: np.ndarray, out: np.ndarray) -> None:
        times_X(Y, out)
        if shift:
            out -= shift * Y
        if scale != 1.0:
            out *= scale
    return product


def _finish(E: np.ndarray, s: int, factor: float) -> np.ndarray:
    """E^(2^s) times factor: the squarings and the trace shift's factor."""
    for _ in range(s):
        E = E @ E
    if factor != 1.0:
        E *= factor
    return E


def expm(X: np.ndarray, times_X: Callable | None = None) -> np.ndarray:
    """exp(X) of a square real matrix (scaling and squaring of a Taylor polynomial, see the module).

    First the trace shift (Al-Mohy and Higham 2011, sect. 3.1): exp(X) = e^mu exp(X - mu I), mu = trace(X) / n,
    when it lowers the norm. Without it a Taylor polynomial of a matrix whose norm comes from negative
    eigenvalues cancels: exp(-8 I) came out 9e-11 off (relative), a cluster of eigenvalues near -8 4e-10.
    times_X(Y, out): out = Y @ X, a product that knows X's structure (`transition.ModalPattern`), used for the
    powers of the Taylor polynomial (with the shift and the scaling applied to its result)."""
    Y, factor, shift, m, q, s = _plan(X)
    return _finish(taylor(Y / 2.0**s, m, q, _scaled_product(times_X, shift, s)), s, factor)


def taylor_update(Y: np.ndarray, u: np.ndarray, v: np.ndarray, m: int) -> np.ndarray:
    """T_m(Y + u v^T) - T_m(Y) (T_m the Taylor polynomial of degree m), a matrix of rank at most m from 2 (m - 1)
    matrix-vector products: sum over i + l <= m - 1 of a_i b_l^T / (i + l + 1)!, a_i = (Y + u v^T)^i u and
    b_l = (Y^T)^l v, from (P^k - Y^k) = sum_{i < k} P^i (P - Y) Y^(k-1-i) with P - Y = u v^T."""
    n = Y.shape[0]
    a, b = np.empty((m, n)), np.empty((m, n))
    a[0], b[0] = u, v
    for i in range(1, m):
        a[i] = Y @ a[i - 1] + u * (v @ a[i - 1])
        b[i] = b[i - 1] @ Y
    k = np.arange(m)
    C = np.zeros((m, m))
    inside = k[:, None] + k[None, :] <= m - 1
    C[inside] = 1.0 / np.array([factorial(int(j) + 1) for j in (k[:, None] + k[None, :])[inside]], dtype=float)
    return a.T @ (C @ b)


def expm_and_update(X: np.ndarray, u: np.ndarray, v: np.ndarray, times_X: Callable | None = None,
                    own: Callable[[], np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(exp(X), exp(X + u v^T)): the first as `expm` computes it (bit for bit), the second from the first's
    Taylor polynomial and a rank-m correction (`taylor_update`: 2 (m - 1) matrix-vector products and one
    product of rank m instead of some 11 matrix products), then as many squarings as the first (s). With
    X's shift mu, degree m and squarings s; where |X + u v^T - mu I|_1 / 2^s exceeds theta_m, the second is
    its own exponential: own() (called only then), else `expm(X + u v^T)`."""
    Y, factor, shift, m, q, s = _plan(X)
    Yg = Y + np.outer(u, v)
    if column_norm(Yg) / 2.0**s > dict((d, t) for d, _, t in TAYLOR_DEGREES)[m]:
        return expm(X, times_X), own() if own is not None else expm(np.asarray(X, dtype=float) + np.outer(u, v))
    Ys = Y / 2.0**s
    T = taylor(Ys, m, q, _scaled_product(times_X, shift, s))
    Tg = T + taylor_update(Ys, np.asarray(u, dtype=float) / 2.0**s, np.asarray(v, dtype=float), m)
    return _finish(T, s, factor), _finish(Tg, s, factor)


def backward_error_theta(m: int, terms: int = 80, u: float = 2.0**-53) -> float:
    """theta_m: the largest x with sum_{k > m} |c_k| x^(k-1) <= u, c_k the series of log(exp(-x) T_m(x)).

    Exact rational series up to x^(m + terms), then bisection in floating point."""
    N = m + terms
    e_minus = [Fraction((-1) ** k, factorial(k)) for k in range(N + 1)]
    g = [sum((e_minus[k - j] * Fraction(1, factorial(j)) for j in range(min(k, m) + 1)), Fraction(0))
         for k in range(N + 1)]
    g[0] -= 1  # exp(-x) T_m(x) - 1 = O(x^(m+1))

    def times(a: list, b: list) -> list:
        out = [Fraction(0)] * (N + 1)
        for i, x in enumerate(a):
            if x:
                for j in range(N + 1 - i):
                    if b[j]:
                        out[i + j] += x * b[j]
        return out

    log_series, power, k = [Fraction(0)] * (N + 1), g, 1
    while any(power):  # log(1 + g) = sum (-1)^(k+1) g^k / k
        for i in range(N + 1):
            log_series[i] += Fraction((-1) ** (k + 1), k) * power[i]
        power, k = times(power, g), k + 1
    coeffs = [abs(float(x)) for x in log_series]

    def bound(x: float) -> float:
        return sum(ck * x ** (i - 1) for i, ck in enumerate(coeffs) if i > 0)

    lo, hi = 0.0, 20.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if bound(mid) <= u else (lo, mid)
    return lo
