"""Exact event-driven propagation of the piecewise-linear drive, eq. (27) or (38).

Within one mesh regime the system is linear and time-invariant, and the short-circuit torque
M(t) = -M0 exp(-a t) sin(Omega t - phase) is the output of a linear generator
z' = [[-a, Omega], [-Omega, -a]] z. The augmented state

    Z = [S x, x', z1, z2, 1, b]        (y = V x, V the undamped modes of (K, M))

therefore obeys Z' = A_r Z exactly, and Z(t + tau) = expm(A_r tau) Z(t). Modal coordinates,
scaled by S = diag(max(omega, omega_mesh)), keep the norm of A_r near the largest
eigenfrequency instead of |M^-1 K| (1e12 here), which keeps expm well conditioned. The flag
b is 1 on the back flank: its load -k_G u_G c is the last column of A, so contact and back
flank share one matrix and the gap has the other (A_gap = A_contact + u ell^T, the mesh spring
taken out); their powers expm(A h / 2^l) come from `transition.py`.

Events. Regime changes (delta = c^T y crossing 0 or -u_G) are looked for on the event grid, of
step h = 2^e h_out (h_out the output step): the longest such step within the finer of
DEFAULT_EVENT_STEP = 1e-4 s and EVENT_GRID_RESOLUTION / omega_mesh (1e-4 s on the default data:
the 10 kHz output grid; e = 3 at 100 kHz output, e = 0 for output at 10 kHz or coarser), or
within a shorter event_step. On each interval, a change of regime at its end or a cubic Hermite
interpolant of delta (values and rates at both ends) leaving the regime marks it. A marked
interval is checked output step by output step in the same way, and a marked output step is
split into halves h_out / 2^j, and only the marked halves further, down to h_out / 2^MAX_LEVEL
(1e-10 s at h_out = 1e-4 s). Below the base level of the matrices the halves are checked on
the Taylor polynomial of delta (`leaf.py`); the event time is the root of the cubic Hermite
interpolant of delta in the last half (its error is of order (omega tau)^4 tau, far below
1e-16 s), and the state is carried across the root exactly: the old regime up to it, the new
one after it, as a correction of the old regime's state at the end of the interval.

Propagation. Stretches without events are not stepped by h: the states at window starts
follow by expm(A M h) (M = 2^p event-grid steps), delta and its rate at the M grid points in
between by M precomputed rows ell^T expm(A j h) (the checks above, vectorized), and the states
on the output grid at the end, by products of expm(A h) with the states of every window at once
(matrix-matrix instead of matrix-vector products), and with an output finer than the event grid,
the output points after each grid point from it by the stacked powers of expm(A h_out). The
output does not change the event grid: output steps of h and of h / 2^e search the same grid and
give the same events and states to rounding. (Inside a marked grid step the finer output checks
its output steps before their base intervals, the output step h all base intervals at once, so a
graze seen at the base level alone could be found at output step h only.) The gap's base-level
matrix comes from the contact's Taylor polynomial and a correction of rank m (the degree) from
matrix-vector products (`transition.base_matrices`): one polynomial of matrix products for both
regimes. The two regimes' flows are then built at once in two threads (THREADS), and the fill's
main pass (the second, or the first when the output step is the grid's) in two halves.
"""
from __future__ import annotations

import contextlib
import contextvars
import os
import time as _time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import scipy.linalg as sl

from ..drive.gear import BACK_FLANK, CONTACT, GAP, MeshEvent
from ..errors import DriveInputError
from .. import cache
from .expm import column_norm
from .hermite import HERMITE_SAMPLES_PY, marked, regime_scalar
from .leaf import LeafSolver
from .system import PiecewiseLinearSystem
from .trajectory import Trajectory
from .transition import Flow, base_level, base_matrices, beta_table, taylor_terms

MAX_LEVEL = 20  # h / 2^20 = 1e-10 s at h = 1e-4 s (levels below the output step)
# The event grid's step (by default) is at most DEFAULT_EVENT_STEP, the output step of a default run, on which
# the propagator was tested and compared, and at most EVENT_GRID_RESOLUTION over the mesh frequency
# omega_mesh = sqrt(k_G c^T M^-1 c) (1.63 on the default data's 10 kHz grid, omega_mesh = 16265 rad/s, whose
# events finer output grids reproduce to 8e-14 s): stiffer meshes get finer grids. omega_mesh alone is no
# measure for a condensed model: in its coordinates c^T M^-1 c lacks the mesh's local modes (omega_mesh = 211
# rad/s at m = 40, whose grid would then miss contact losses of 2 ms). A finer output step than the event grid's
# is filled in between its points.
DEFAULT_EVENT_STEP = 1e-4  # s
EVENT_GRID_RESOLUTION = 1.7
WINDOW_SPAN = {"stiff": 1.6e-3, "gap": 4e-4}  # s: the event-free stretch one state product spans
MAX_WINDOW_LEVEL = 6  # at most 64 output steps per window
CHUNK = 7  # levels checked at once inside a marked interval (2^7 intervals)
FLOW_OF = {CONTACT: "stiff", BACK_FLANK: "stiff", GAP: "gap"}
# BLAS threads during a run (threadpoolctl, when installed); None: the library's default. The run is
# made of matrix-vector and small matrix products (N = 2n + 4), for which a second thread costs more
# than it brings: measured on 2 shared cores, the default (2 threads) made the full 10 kHz run 3 to 8
# times slower.
BLAS_THREADS: int | None = 1
# Threads of a run's matrix work: the regime flows are built at once (after the contact's Taylor polynomial, which
# gives both base matrices: `_prepare_flows`), and the fill's main pass runs in two halves; their products release
# the interpreter lock and take one BLAS thread each. THREADS = None: the environment's EXUDYN_DRIVE_THREADS, else 2
# (a sweep's worker processes, one per core, get 1: `studies.executors.single_threaded_children`); 1: one after the
# other. Only for systems of at least THREADS_MIN_STATE states. Measured, the matrix stage of a single run (median of
# 9 to 15, interleaved): with each regime's own polynomial (an Intel Xeon) the full drive (378 states) 0.13 instead
# of 0.20 s, the condensed m = 120 (244) 0.046 instead of 0.067 s, m = 80 (164) 0.024 instead of 0.030 s, but m = 60
# (124) 0.016 instead of 0.013 s and m = 40 (84) 0.0095 instead of 0.0062 s; with the one polynomial (an AMD EPYC
# whose second core is at times busy) 0.090 to 0.104 against 0.107 to 0.133 s for the full drive in one hour, and
# 0.112 s either way in another (m = 120 0.030 and 0.031 s, m = 80 0.0135 against 0.011 s).
THREADS: int | None = None
THREADS_MIN_STATE = 150
STACK = 3  # output steps after a state that the fill forms in one product (`_step_stack`)
_controller = None


def _blas_limit():
    global _controller
    if BLAS_THREADS is None:
        return contextlib.nullcontext()
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:
            return contextlib.nullcontext()
        _controller = ThreadpoolController()
    return _controller.limit(limits=BLAS_THREADS, user_api="blas")


def thread_count() -> int:
    """THREADS, or EXUDYN_DRIVE_THREADS from the environment (default 2)."""
    if THREADS is not None:
        if not (isinstance(THREADS, int) and THREADS >= 1):
            raise DriveInputError(f"reference.exact.THREADS = {THREADS!r}: expected a whole number of threads, at "
                                  "least 1, or None (from the environment)")
        return THREADS
    value = os.environ.get("EXUDYN_DRIVE_THREADS", "2")
    if not (value.strip().isdecimal() and value.strip().isascii() and int(value) >= 1):
        raise DriveInputError(f"EXUDYN_DRIVE_THREADS = {value!r}: expected a whole number of threads, at least 1")
    return int(value)


def _in_threads(tasks: list, N: int) -> None:
    """Run the calls (function, *args) at once in `thread_count` threads, each in a copy of the caller's context
    (numpy's error state included: a caller's np.errstate holds there too); one after the other for one thread
    or a system of fewer than THREADS_MIN_STATE states N."""
    threads = thread_count()  # (also checked where it is not used: a bad value is refused on every system)
    threads = threads if N >= THREADS_MIN_STATE else 1
    if threads > 1 and len(tasks) > 1:
        with ThreadPoolExecutor(max_workers=min(threads, len(tasks))) as pool:
            for future in [pool.submit(contextvars.copy_context().run, *task) for task in tasks]:
                future.result()
    else:
        for f, *args in tasks:
            f(*args)


def _hermite_root(d0: float, v0: float, d1: float, v1: float, thr: float) -> float:
    """The root in [0, 1] of the cubic Hermite interpolant of delta - thr (v: rates times tau).

    d0 - thr and d1 - thr have opposite signs (a regime change over the interval): bisection of the
    bracket, finished by Newton steps that stay inside it.
    """
    a = 2 * d0 + v0 - 2 * d1 + v1
    b = -3 * d0 - 2 * v0 + 3 * d1 - v1
    c, e = v0, d0 - thr

    def f(x: float) -> float:
        return ((a * x + b) * x + c) * x + e

    lo, hi, f_lo = 0.0, 1.0, e
    if f_lo == 0.0:
        return 0.0
    if f_lo * f(1.0) > 0.0:  # no sign change (rounding at a threshold): the secant
        return min(max((thr - d0) / (d1 - d0), 0.0), 1.0) if d1 != d0 else 1.0
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        if f(mid) * f_lo > 0.0:
            lo, f_lo = mid, f(mid)
        else:
            hi = mid
    x = 0.5 * (lo + hi)
    for _ in range(6):
        fx, dfx = f(x), (3 * a * x + 2 * b) * x + c
        if fx == 0.0 or dfx == 0.0:
            break
        x_new = x - fx / dfx
        if not lo <= x_new <= hi:
            break
        if abs(x_new - x) <= 1e-16:
            x = x_new
            break
        x = x_new
    return float(x)


_NO_HIT = np.empty(0, dtype=int)


def event_grid_level(h_out: float, limit: float, norm: float) -> int:
    """The largest e >= 0 with h_out 2^e <= limit (the event grid, 2^e output steps) and expm(A h_out) among
    the flow's levels (e at most the base level of the event grid's step; norm = |A|_1)."""
    e = 0
    while h_out * 2.0 ** (e + 1) <= limit * (1 + 1e-9) and e < MAX_LEVEL:
        e += 1
    while e > base_level(norm, h_out * 2.0**e):
        e -= 1
    return e


def _modes(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(omega^2, V, V^T K V) of the undamped modes of (K, M), V^T M V = I (read-only: they may be shared)."""
    w2, V = sl.eigh(K, M)
    Km = V.T @ K @ V
    for a in (w2, V, Km):
        a.setflags(write=False)
    return w2, V, Km


class ExactPropagator:
    """Propagates a `PiecewiseLinearSystem` exactly; output every h, event grid 2^e h (`event_grid_level`).

    event_step: the longest step of the event grid [s], at least h, at most the default: the finer of
    DEFAULT_EVENT_STEP and EVENT_GRID_RESOLUTION / omega_mesh (a longer event_step leaves the default;
    h itself: every output interval is checked, as a finer search for shallow grazes needs).
    """

    def __init__(self, system: PiecewiseLinearSystem, h: float, event_step: float | None = None):
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"output step h = {h}: expected a positive time step in s")
        if event_step is not None and not (np.isfinite(event_step) and event_step >= h * (1 - 1e-9)):
            raise ValueError(f"event_step = {event_step}: expected a time step in s of at least the output step {h}")
        self.system, self.h_out = system, float(h)
        t_init = _time.perf_counter()
        self._modes_key = cache.digest(system.K, system.M)
        with _blas_limit():
            w2, V, self._Km = cache.cached("modes", self._modes_key, lambda: _modes(system.K, system.M))
        self.V = V
        self.omega = np.sqrt(np.clip(w2, 0.0, None))
        c_m = V.T @ system.c
        omega_mesh = np.sqrt(system.k_G * (c_m @ c_m))
        self.scale = np.maximum(self.omega, omega_mesh)
        self.c_m = c_m
        n = system.n
        self.n = n
        self.N = 2 * n + 4
        # delta and its rate as functionals of Z; the gap's change of A is u ell^T
        self.ell = np.concatenate([c_m / self.scale, np.zeros(n + 4)])
        self.ell_dot = np.concatenate([np.zeros(n), c_m, np.zeros(4)])
        self.u = np.concatenate([np.zeros(n), system.k_G * c_m, np.zeros(4)])
        self.e_b = np.zeros(self.N)
        self.e_b[-1] = 1.0
        self.A = {"stiff": self._stiff_matrix()}
        if system.backlash:
            self.A["gap"] = self.A["stiff"] + np.outer(self.u, self.ell)
        norm = max(column_norm(A) for A in self.A.values())
        limit = min(DEFAULT_EVENT_STEP, EVENT_GRID_RESOLUTION / max(float(omega_mesh), 1e-300))
        if event_step is not None:  # a finer grid than the default; a coarser one would miss contact losses
            limit = min(max(event_step, self.h_out), limit)
        self.fine = event_grid_level(self.h_out, limit, norm)
        self.h = self.h_out * 2.0**self.fine  # the event grid: 2^fine output steps
        self.base = base_level(norm, self.h)
        self.max_level = max(MAX_LEVEL + self.fine, self.base)
        K = taylor_terms(norm * self.h / 2.0**self.base)
        beta = cache.cached("beta_table", cache.digest(K), lambda: beta_table(K))
        self.leaf = LeafSolver(K, beta, self._check, _hermite_root, system.u_G, self.base,
                               self.max_level)
        self._flows: dict[str, Flow] = {}
        self._digests: dict[str, bytes] = {}
        self._derived: dict[tuple, np.ndarray] = {}
        self.regimes_used: set[int] = set()
        self.window_level = {r: int(min(MAX_WINDOW_LEVEL, max(0, round(np.log2(WINDOW_SPAN[f] / self.h)))))
                             for r, f in FLOW_OF.items()}
        self.timing = dict.fromkeys(("modes", "matrices", "stretches", "events", "fill", "output"), 0.0)
        self.timing["modes"] = _time.perf_counter() - t_init

    # ---- the regime matrices ----
    def _stiff_matrix(self) -> np.ndarray:
        """A of contact (b = 0) and back flank (b = 1): the back-flank load in the last column."""
        s = self.system
        V, S, n, Km = self.V, self.scale, self.n, self._Km
        A = np.zeros((self.N, self.N))
        A[:n, n:2 * n] = np.diag(S)
        A[n:2 * n, :n] = -Km / S[None, :]
        A[n:2 * n, n:2 * n] = -V.T @ s.B @ V
        A[n:2 * n, 2 * n] = -s.torque.M0 * (V.T @ s.load_shape)
        A[n:2 * n, 2 * n + 2] = V.T @ s.f_const
        if s.backlash:
            A[n:2 * n, 2 * n + 3] = V.T @ (-s.k_G * s.u_G * s.c)
        a, Om = s.torque.decay, s.torque.Omega
        A[2 * n:2 * n + 2, 2 * n:2 * n + 2] = [[-a, Om], [-Om, -a]]
        return A

    def flow(self, r: int) -> Flow:
        """The flow of regime r (built on first use, with the run's BLAS threads also outside a run: a threaded
        product would round otherwise than the run's own)."""
        key = FLOW_OF[r]
        if key not in self._flows:
            with _blas_limit():
                self._build_flow(key)
        self.regimes_used.add(r)
        return self._flows[key]

    def _flow_args(self, key: str) -> tuple:
        return self.A[key], self.h, self.base, self.ell, self.u, self.e_b, self.leaf.K, self.n

    def _flow_digest(self, key: str) -> bytes:
        """The cache key of flow ``key`` (computed once); the gap's holds the contact's key too (its base matrix
        comes from the contact's Taylor polynomial, `transition.base_matrices`)."""
        if key not in self._digests:
            contact = (self._flow_digest("stiff"),) if key == "gap" else ()
            self._digests[key] = cache.digest(*self._flow_args(key), *contact)
        return self._digests[key]

    def _base_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """expm(A tau) of contact and gap on the base level tau = h / 2^base (`transition.base_matrices`)."""
        return base_matrices(self.A["stiff"], self.u, self.ell, self.h / 2.0**self.base, self.n)

    def _build_flow(self, key: str, base_matrix: np.ndarray | None = None) -> None:
        """The flow ``key`` (from `cache` or computed; base_matrix: its expm on the base level, if at hand)."""
        def compute() -> Flow:
            base = base_matrix if base_matrix is not None or key != "gap" else self._base_matrices()[1]
            return Flow(*self._flow_args(key), base_matrix=base)
        self._flows[key] = cache.cached("flow", self._flow_digest(key), compute)

    def _prepare(self, key: str, base_matrix: np.ndarray | None = None) -> None:
        """The flow ``key`` with what a run takes of it: the window's matrix and check rows, the rows of the first
        block of the event search and of the output steps of an event-grid step, the fill's step matrices."""
        self._build_flow(key, base_matrix)
        F, p = self._flows[key], self.window_level[next(r for r, f in FLOW_OF.items() if f == key)]
        F.matrix(-p)
        F.rows(0, p, self.ell, self.ell_dot)
        if self.base:
            lev, q = self._block_levels(0)
            F.rows(lev, q, self.ell, self.ell_dot)
        self._physical_step(key, 0)
        if self.fine:
            F.rows(self.fine, self.fine, self.ell, self.ell_dot)
            self._step_stack(key)

    def _prepare_flows(self) -> None:
        """`_prepare` every flow of the system, at once in threads (`_in_threads`; numpy's products release the
        interpreter lock). With the gap to compute, first the two base matrices, the gap's from the contact's
        Taylor polynomial (`_base_matrices`: one polynomial of matrix products instead of two)."""
        t0 = _time.perf_counter()
        keys = [key for key in ("stiff", "gap") if key in self.A and key not in self._flows]
        bases: dict[str, np.ndarray] = {}
        if "gap" in keys and cache.lookup("flow", self._flow_digest("gap")) is None:
            bases = dict(zip(("stiff", "gap"), self._base_matrices()))
        _in_threads([(self._prepare, key, bases.get(key)) for key in keys], self.N)
        self.timing["matrices"] += _time.perf_counter() - t0

    @staticmethod
    def _flag(r: int) -> float:
        return 1.0 if r == BACK_FLANK else 0.0

    # ---- regime logic ----
    def _check(self, r: int, d0: float, v0: float, d1: float, v1: float) -> tuple[bool, int]:
        u = self.system.u_G
        r1 = regime_scalar(d1, u) if self.system.backlash else CONTACT
        if r1 != r:
            return True, r1
        for th in HERMITE_SAMPLES_PY:  # plain floats: this runs for every split interval
            dh = (2 * th**3 - 3 * th**2 + 1) * d0 + (th**3 - 2 * th**2 + th) * v0 + \
                (-2 * th**3 + 3 * th**2) * d1 + (th**3 - th**2) * v1
            if dh != dh or regime_scalar(dh, u) != r:  # NaN counts as outside
                return True, r1
        return False, r1

    def _event_step(self, Z: np.ndarray, r: int, t0: float, events: list) -> tuple[np.ndarray, int]:
        """State and regime at the end of the marked grid interval [t0, t0 + h] that starts at Z in regime r."""
        return self._block(0, Z, r, t0, events)

    def _block(self, level: int, Z: np.ndarray, r: int, t0: float, events: list) -> tuple[np.ndarray, int]:
        """The marked interval [t0, t0 + h / 2^level] from Z in regime r: state and regime at its end.

        Its 2^q intervals of level + q (q <= CHUNK, down to the base level) are checked at once: delta
        and its rate at their ends are the flow's rows times the state (no states in between), and the
        marked ones, in time order, are refined by the next block, or at the base level by the leaf
        solver. After a marked interval the rows of the (new) regime are applied to its end state.
        """
        if level == self.base:
            return self.leaf.solve(self.flow, self._flag, Z, self.flow(r).matrix(level) @ Z, r, t0,
                                   self.h / 2.0**level, events)
        lev, q = self._block_levels(level)
        n = 2**q
        length = self.h / 2.0**lev
        i = 0
        while True:
            F = self.flow(r)
            d, v = self._ends(F, lev, q, Z, n - i, length)
            hit = np.flatnonzero(marked(r, d, v, self.system.u_G))
            if not hit.size:
                return self._jump(F, Z, n - i, lev), r
            j = int(hit[0])
            Z, r = self._block(lev, self._jump(F, Z, j, lev), r, t0 + (i + j) * length, events)
            i += j + 1
            if i == n:
                return Z, r

    def _block_levels(self, level: int) -> tuple[int, int]:
        """(level + q, q) of the block after ``level``: the levels left to the base in near-equal blocks of at
        most CHUNK."""
        rest = self.base - level
        q = -(-rest // -(-rest // CHUNK))
        return level + q, q

    def _fine_steps(self, Z: np.ndarray, r: int, k: int, count: int, events: list, windows: list
                    ) -> tuple[np.ndarray, int, str]:
        """``count`` (at most 2^fine) output steps from output point k (state Z, regime r), each checked as the
        event grid's steps are; the marked ones refined by `_block`. Appends the windows of their points. Stops,
        with the message (else ""), at the first point beyond the divergence limit or not finite, as the main
        loop does on the event grid: before a marked step, or at its end."""
        e, i = self.fine, 0
        while i < count:
            F = self.flow(r)
            d, v = self._ends(F, e, e, Z, count - i, self.h_out)
            hit = np.flatnonzero(marked(r, d, v, self.system.u_G)) if self.system.backlash else _NO_HIT
            j = int(hit[0]) if hit.size else count - i  # the first marked step, or none
            with np.errstate(invalid="ignore"):
                beyond = np.flatnonzero(~np.isfinite(d[1:j + 1]) | (np.abs(d[1:j + 1]) > self.divergence_limit))
            if beyond.size:  # a point up to the start of the marked step
                p = int(beyond[0]) + 1
                return Z, r, self._stop(windows, k + i, p, float(abs(d[p])), r, Z)
            if not hit.size:
                windows.append((k + i, count - i, r, Z))
                return self._jump(F, Z, count - i, e), r, ""
            windows.append((k + i, j + 1, r, Z))  # up to the start of the marked output step
            Z = self._jump(F, Z, j, e)
            if not np.all(np.isfinite(Z)):  # overflow where delta does not look: no event search on it
                return Z, r, self._not_finite(k + i + j)
            Z, r = self._block(e, Z, r, (k + i + j) * self.h_out, events)
            i += j + 1
            if i < count:  # (the state at the last point is checked by the main loop)
                if not np.all(np.isfinite(Z)):
                    return Z, r, self._not_finite(k + i)
                dz = abs(float(self.ell @ Z))
                if dz > self.divergence_limit:
                    return Z, r, self._stop(windows, k + i, 0, dz, r, Z)
        return Z, r, ""

    def _stop(self, windows: list, k: int, steps: int, d: float, r: int, Z: np.ndarray) -> str:
        """Stop ``steps`` output steps after point k (state Z, regime r), where |delta| = d is beyond the limit
        (that point kept) or not finite (kept up to the one before): the window of the points, and the message."""
        finite = bool(np.isfinite(d))
        windows.append((k, steps + finite, r, Z))
        return self._diverged(d, k + steps) if finite else self._not_finite(k + steps)

    def _not_finite(self, k: int) -> str:
        """The stop message for a state not finite at output point k."""
        return f"diverged: state not finite at t = {k * self.h_out:.6g} s"

    def _diverged(self, d: float, k: int) -> str:
        """The stop message for |delta| = d beyond the limit at output point k."""
        return (f"diverged: mesh deformation |delta| = {d:.3g} m at t = {k * self.h_out:.6g} s exceeds "
                f"{self.divergence_limit:.3g} m (1000 x max(u_G, |delta_0|))")

    def _first_beyond(self, r: int, Z: np.ndarray) -> tuple[int, float]:
        """The first of the 2^fine output points after Z (1..2^fine) where delta is not finite or beyond the
        divergence limit, and |delta| there; the last point if rounding put none there."""
        d = self._ends(self.flow(r), self.fine, self.fine, Z, 2**self.fine, self.h_out)[0][1:]
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(d) | (np.abs(d) > self.divergence_limit)
        m = int(np.argmax(bad)) + 1 if np.count_nonzero(bad) else d.size
        return m, float(abs(d[m - 1]))

    def _ends(self, F: Flow, level: int, q: int, Z: np.ndarray, m: int, length: float
              ) -> tuple[np.ndarray, np.ndarray]:
        """delta and its rate times ``length`` at Z and at the m (at most 2^q) points of level ``level`` after it:
        the flow's rows times Z (no states in between)."""
        D = F.rows(level, q, self.ell, self.ell_dot)[:2 * m] @ Z
        return np.concatenate([[self.ell @ Z], D[0::2]]), np.concatenate([[self.ell_dot @ Z], D[1::2]]) * length

    def _jump(self, F: Flow, Z: np.ndarray, m: int, level: int = 0) -> np.ndarray:
        """The state m intervals of level ``level`` on (no event in between), by the binary digits of m."""
        while m:
            if m & 1:
                Z = F.matrix(level) @ Z
            m >>= 1
            level -= 1
        return Z

    # ---- event-free stretches ----
    def _scan(self, r: int, Z: np.ndarray, M: int) -> tuple[int, str, float]:
        """The first of the next M grid intervals that is marked (1..M; 0 if none), why, and |delta| there.

        delta and its rate at the M + 1 points are the flow's rows times Z (`_ends`: one product of 2 M
        rows), and the Hermite samples in between follow from them (`hermite.marked`).
        """
        d, v = self._ends(self.flow(r), 0, self.window_level[r], Z, M, self.h)
        bad = marked(r, d, v, self.system.u_G) if self.system.backlash else ~np.isfinite(d[1:])
        # (np.count_nonzero for "any": a third of the time of ndarray.any on these short arrays, and most
        # windows have nothing marked)
        first = int(np.argmax(bad)) + 1 if np.count_nonzero(bad) else 0
        big = np.abs(d[1:first or None]) > self.divergence_limit
        if np.count_nonzero(big):
            j = int(np.argmax(big)) + 1
            return j, "diverged", float(abs(d[j]))
        if not first:
            return 0, "", 0.0
        return first, "event" if np.isfinite(d[first]) else "nonfinite", float(abs(d[first]))

    def _to_physical(self, Z: np.ndarray) -> np.ndarray:
        """Rows of modal states Z (k, N) -> [y, y', z, 1, b] (y = V x, x = Z[:n] / S)."""
        n = self.n
        out = np.empty_like(Z)
        out[:, :n] = (Z[:, :n] / self.scale) @ self.V.T
        out[:, n:2 * n] = Z[:, n:2 * n] @ self.V.T
        out[:, 2 * n:] = Z[:, 2 * n:]
        return out

    def _kept(self, kind: str, key: str, level: int, compute) -> np.ndarray:
        """A matrix derived from flow ``key``: kept by this propagator (a run prepares it in `_prepare` and uses
        it in the fill, also with `cache` off) and shared through `cache` between propagators."""
        if (kind, key, level) not in self._derived:
            self._derived[(kind, key, level)] = cache.cached(
                kind, self._flow_digest(key) + self._modes_key + cache.digest(level), compute)
        return self._derived[(kind, key, level)]

    def _physical_step(self, key: str, level: int) -> np.ndarray:
        """expm(A h / 2^level) of a flow in the coordinates [y, y', z, 1, b]: T Phi T^-1, T^-1 from V^T M V = I."""
        return self._kept("physical_step", key, level, lambda: self._compute_physical_step(key, level))

    def _compute_physical_step(self, key: str, level: int) -> np.ndarray:
        P, n, V = self._flows[key].matrix(level), self.n, self.V
        VtM = V.T @ self.system.M
        Q = np.empty_like(P)
        Q[:n] = (V / self.scale) @ P[:n]
        Q[n:2 * n] = V @ P[n:2 * n]
        Q[2 * n:] = P[2 * n:]
        out = np.empty_like(P)
        out[:, :n] = Q[:, :n] @ (self.scale[:, None] * VtM)
        out[:, n:2 * n] = Q[:, n:2 * n] @ VtM
        out[:, 2 * n:] = Q[:, 2 * n:]
        out.setflags(write=False)
        return out

    @staticmethod
    def _chain(out: np.ndarray, starts: np.ndarray, counts: np.ndarray, stride: int, PT: np.ndarray) -> None:
        """out[s + j stride] = out[s + (j - 1) stride] @ PT for j = 1..count - 1 of every (s, count), all s at once
        (the rows longest first, so that each product takes a leading block of them)."""
        order = np.argsort(-counts, kind="stable")
        starts, counts = starts[order], counts[order]
        states, work = out[starts], np.empty((starts.size, PT.shape[1]))  # two buffers, in turn
        for j in range(1, int(counts[0]) if counts.size else 0):
            m = int(np.searchsorted(-counts, -j, side="left"))  # the rows with count > j
            np.matmul(states[:m], PT, out=work[:m])
            out[starts[:m] + j * stride] = work[:m]
            states, work = work, states

    def _step_stack(self, key: str) -> np.ndarray:
        """(N, S N): the transposed physical steps [P^1 ... P^S] of one output step, S = min(2^fine - 1, STACK),
        P^j = P^(j-1) P (the fill's second pass: S output points after a state in one product)."""
        def stack() -> np.ndarray:
            P = self._physical_step(key, self.fine)
            S, N = min(2**self.fine - 1, STACK), self.N
            out, Pj = np.empty((N, S * N)), P
            for j in range(S):
                if j:
                    Pj = Pj @ P
                out[:, j * N:(j + 1) * N] = Pj.T
            out.setflags(write=False)
            return out
        return self._kept("step_stack", key, self.fine, stack)

    def _spread(self, out: np.ndarray, points: np.ndarray, after: np.ndarray, key: str) -> None:
        """out[p + j] for j = 1..a - 1 of every event-grid point p with a = after[.] output points (itself
        included): the points with a whole grid step after them by the stacked powers (`_step_stack`, one
        product per S output points of all of them), the others (a window's last) by `_chain`."""
        g, N = 2**self.fine, self.N
        full = after == g
        if not np.all(full):
            self._chain(out, points[~full], after[~full], 1, self._physical_step(key, self.fine).T)
        base = points[full]
        if not base.size:
            return
        stack = self._step_stack(key)
        S = stack.shape[1] // N
        for c in range(0, g - 1, S):
            w = min(S, g - 1 - c)
            W = out[base] @ stack[:, :w * N]  # (points, w N): the w output points after each
            out[(base[:, None] + np.arange(1, w + 1)).ravel()] = W.reshape(-1, N)
            base = base + w

    def _fill(self, windows: list, nt: int) -> np.ndarray:
        """All output states (nt, N) in the coordinates [y, y', z, 1, b]: each window's start from its modal
        state, then products with the physical step matrices and the states of every window at once. With an
        event grid of g > 1 output steps: first the event-grid points of every window (expm(A g h_out)), then
        the output points after each of them (`_spread`), both as products over all windows. The pass that does
        most of the work (the second, or the first when the output step is the grid's) runs in halves that write
        disjoint rows, in threads (`_in_threads`; at 10 kHz 0.027 against 0.035 s, median of 9)."""
        out = np.empty((nt, self.N))
        out[np.array([w[0] for w in windows])] = self._to_physical(np.array([w[3] for w in windows]))
        g = 2**self.fine
        groups: dict[str, list] = {}
        for k0, count, r, _ in windows:
            if count > 1:
                groups.setdefault(FLOW_OF[r], []).append((k0, count))
        first, second = [], []
        for key, group in groups.items():
            k0s, counts = np.array([w[0] for w in group]), np.array([w[1] for w in group])
            coarse = (counts - 1) // g + 1  # event-grid points of each window (its start included)
            if g == 1:  # two halves, every other window by length (about equal work)
                order = np.argsort(-coarse, kind="stable")
                first += [(self._chain, out, k0s[half], coarse[half], g, self._physical_step(key, 0).T)
                          for half in (order[0::2], order[1::2])]
            else:
                self._chain(out, k0s, coarse, g, self._physical_step(key, 0).T)
                points = np.repeat(k0s, coarse) + g * (np.arange(coarse.sum()) - np.repeat(np.cumsum(coarse) - coarse, coarse))
                after = np.minimum(g, np.repeat(k0s + counts, coarse) - points)  # the point and its output points after it
                half = points.size // 2
                second += [(self._spread, out, points[:half], after[:half], key),
                           (self._spread, out, points[half:], after[half:], key)]
        _in_threads(first + second, self.N)  # (one of them is empty)
        return out

    def _stop_in_output(self, out: np.ndarray, message: str) -> tuple[np.ndarray, str]:
        """The output up to its first non-finite point (the stepping sees one at a window's end at the earliest),
        and on an event grid coarser than the output up to its first point beyond the divergence limit (the
        stepping checks the grid's points); the stop message for that point, else ``message``."""
        # a row with a NaN or an infinity has a non-finite sum (so has one beyond 1e307: diverged in any case);
        # one matrix-vector product instead of a test per element
        bad = np.flatnonzero(~np.isfinite(out @ np.ones(self.N)))
        if bad.size:
            out = out[:int(bad[0])]
            message = self._not_finite(out.shape[0])
        if self.fine:
            with np.errstate(invalid="ignore"):
                beyond = np.flatnonzero(np.abs(out[:, :self.n] @ self.system.c) > self.divergence_limit)
            if beyond.size and (beyond[0] < out.shape[0] - 1 or not message.startswith("diverged: mesh deformation")):
                out = out[:int(beyond[0]) + 1]
                message = self._diverged(float(abs(out[-1, :self.n] @ self.system.c)), out.shape[0] - 1)
        return out, message

    # ---- public ----
    def initial_state(self, y0: np.ndarray, yd0: np.ndarray) -> np.ndarray:
        s = self.system
        x0 = self.V.T @ (s.M @ y0)
        xd0 = self.V.T @ (s.M @ yd0)
        ph = s.torque.phase
        Z = np.concatenate([self.scale * x0, xd0, [np.sin(-ph), np.cos(-ph), 1.0, 0.0]])
        Z[-1] = self._flag(s.regime_of(float(self.ell @ Z)))
        return Z

    def run(self, t_end: float, y0: np.ndarray | None = None, yd0: np.ndarray | None = None) -> Trajectory:
        """Propagate from t = 0 to t_end; output every h (t_end rounded to a whole step)."""
        with _blas_limit():
            return self._run(t_end, y0, yd0)

    def _run(self, t_end: float, y0: np.ndarray | None, yd0: np.ndarray | None) -> Trajectory:
        s, h_out = self.system, self.h_out
        t_wall = _time.perf_counter()
        y0 = s.y0 if y0 is None else y0
        yd0 = np.zeros(s.n) if yd0 is None else yd0
        n_steps = int(round(t_end / h_out))
        self._prepare_flows()  # the matrices, timed on their own
        t_run = _time.perf_counter()
        Z = self.initial_state(y0, yd0)
        r = s.regime_of(float(self.ell @ Z))
        self.divergence_limit = 1e3 * max(s.u_G, abs(float(self.ell @ Z)), 1e-9)

        windows: list[tuple[int, int, int, np.ndarray]] = []  # (first output index, count, regime, state)
        events: list[MeshEvent] = []
        message, k, g = "", 0, 2**self.fine  # k counts output steps; g of them make an event-grid step
        while True:
            left = n_steps - k
            if left == 0:
                windows.append((k, 1, r, Z))
                break
            if left < g:  # the last output steps, less than an event-grid step
                t_ev = _time.perf_counter()
                Z, r, message = self._fine_steps(Z, r, k, left, events, windows)
                k = n_steps
                self.timing["events"] += _time.perf_counter() - t_ev
                if message:
                    break
            else:
                p = self.window_level[r]
                M = min(2**p, left // g)
                j, why, d = self._scan(r, Z, M)
                if not j:
                    if M < 2**p and M * g == left:  # the last stretch, up to t_end
                        windows.append((k, M * g + 1, r, Z))
                        break
                    windows.append((k, M * g, r, Z))
                    F = self.flow(r)
                    Z, k = (F.matrix(-p) @ Z if M == 2**p else self._jump(F, Z, M)), k + M * g
                    continue
                if why in ("nonfinite", "diverged"):
                    if g > 1:  # the first output point of event-grid step j that is non-finite or beyond the limit
                        m, d = self._first_beyond(r, self._jump(self.flow(r), Z, j - 1))
                        j = (j - 1) * g + m  # output steps from k to it
                    message = self._stop(windows, k, j, d, r, Z)
                    break
                t_ev = _time.perf_counter()
                if g == 1:
                    windows.append((k, j, r, Z))  # the grid points up to the marked interval
                elif j > 1:
                    windows.append((k, (j - 1) * g, r, Z))
                Z, k = self._jump(self.flow(r), Z, j - 1), k + (j - 1) * g
                if not np.all(np.isfinite(Z)):  # overflow where delta does not look: no event search on it
                    message = self._not_finite(k)
                    break
                if g == 1:
                    Z, r = self._event_step(Z, r, k * h_out, events)
                else:  # the marked event-grid step output step by output step
                    Z, r, message = self._fine_steps(Z, r, k, g, events, windows)
                k += g
                self.timing["events"] += _time.perf_counter() - t_ev
                if message:
                    break
            if not np.all(np.isfinite(Z)):
                message = self._not_finite(k)
                break
            d = abs(float(self.ell @ Z))
            if d > self.divergence_limit:
                message = self._stop(windows, k, 0, d, r, Z)
                break
        t_fill = _time.perf_counter()
        self.timing["stretches"] = t_fill - t_run - self.timing["events"]
        out = self._fill(windows, max(k0 + count for k0, count, _, _ in windows))
        out, message = self._stop_in_output(out, message)
        nt = out.shape[0]
        if message:  # (a stopped run's stepping may have gone past its last output point)
            events = [ev for ev in events if ev.time <= (nt - 1) * h_out]
        t_out = _time.perf_counter()
        self.timing["fill"] = t_out - t_fill
        n = self.n
        y, yd = out[:, :n].T, out[:, n:2 * n].T  # views (n, nt) of the grid states
        t = np.arange(nt) * h_out
        self.timing["output"] = _time.perf_counter() - t_out
        info = {"h": h_out, "event_grid_step": self.h, "event_grid_stride": g, "steps": nt - 1,
                "regimes_used": sorted(self.regimes_used), "base_level": self.base,
                "windows": len(windows), "wall_time_s": _time.perf_counter() - t_wall,
                "time_s": dict(self.timing)}
        return Trajectory(t=t, y=y, yd=yd, events=tuple(events), solver="exact", info=info,
                          complete=not message, message=message)


def propagate_exact(system: PiecewiseLinearSystem, t_end: float, h: float = 1e-4,
                    y0: np.ndarray | None = None, yd0: np.ndarray | None = None,
                    event_step: float | None = None) -> Trajectory:
    """Exact solution of the piecewise-linear system on [0, t_end] at output step h (event grid: `ExactPropagator`)."""
    return ExactPropagator(system, h, event_step).run(t_end, y0, yd0)
