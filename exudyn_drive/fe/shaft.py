"""A shaft from beam elements, rigid discs and supports: its matrices, modes and Campbell diagram.

Global coordinates: 6 per node, node k owns indices 6 k ... 6 k + 5 in the order
``DOF_NAMES = ("u", "v", "w", "phi", "theta", "psi")`` (see :mod:`exudyn_drive.fe.beam`).
Equations of motion: ``M q'' + (D + Omega G) q' + K q = f`` with spin speed Omega about +x
(standard rotor FE assembly, Nelson & McVaugh 1976; Friswell et al. 2010, ch. 5); bearings may
make D and K depend on Omega.  Fixed coordinates are removed (their rows and columns deleted:
exact for a homogeneous constraint q_i = 0), not held by penalty springs.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
import math
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import DriveInputError
from .beam import Section, beam_gyroscopic_matrix, beam_matrices
from .campbell import Campbell, campbell
from .modal import Modes, rotor_modes
from .rigid import Disc
from .supports import DOF_NAMES, Bearing, PointSpring

__all__ = ["DOF_NAMES", "PointSpring", "Shaft", "ShaftMatrices", "ShaftSystem", "dof"]

_GROUP = {"u": "axial", "v": "lateral", "w": "lateral", "phi": "torsion", "theta": "lateral", "psi": "lateral"}


def dof(node: int, name: str) -> int:
    """Global index 6 * node + k of coordinate ``name`` (one of DOF_NAMES) of ``node``."""
    if name not in DOF_NAMES:
        raise DriveInputError(f"name must be one of {DOF_NAMES}, got {name!r}")
    if int(node) != node or node < 0:
        raise DriveInputError(f"node must be a non-negative integer, got {node!r}")
    return 6 * int(node) + DOF_NAMES.index(name)


@dataclass(frozen=True)
class ShaftMatrices:
    """Assembled (6 n, 6 n) mass M, stiffness K, unit-spin gyroscopic G and damping D."""

    M: np.ndarray
    K: np.ndarray
    G: np.ndarray
    D: np.ndarray

    @property
    def n_nodes(self) -> int:
        return self.M.shape[0] // 6

    def dof(self, node: int, name: str) -> int:
        """Global index of coordinate ``name`` of ``node`` (see :func:`dof`)."""
        if not 0 <= node < self.n_nodes:
            raise DriveInputError(f"node {node!r} out of range 0..{self.n_nodes - 1}")
        return dof(node, name)


@dataclass(frozen=True)
class ShaftSystem:
    """The shaft at one speed on its free coordinates: M q'' + (D + speed G) q' + K q = 0.

    free: global indices (into the n_coordinates = 6 n coordinates) of the rows and columns kept.
    """

    speed: float
    M: np.ndarray
    D: np.ndarray
    G: np.ndarray
    K: np.ndarray
    free: np.ndarray
    n_coordinates: int

    def expand(self, x: np.ndarray) -> np.ndarray:
        """Vectors on the free coordinates (rows) to all coordinates, zero where fixed."""
        out = np.zeros((self.n_coordinates,) + x.shape[1:], dtype=x.dtype)
        out[self.free] = x
        return out


@dataclass(frozen=True)
class Shaft:
    """Shaft on nodes ``node_x`` (m, strictly increasing), one Section per element.

    ``Section.length`` must equal the node spacing (relative tolerance 1e-9); use
    :meth:`from_sections` to derive ``node_x`` from the section lengths instead.
    Disc, spring and bearing nodes are 0-based indices into ``node_x``; ``fixed`` lists
    (node, coordinate name) pairs held at zero (see :func:`~exudyn_drive.fe.supports.pinned`).
    """

    node_x: tuple[float, ...]
    sections: tuple[Section, ...]
    discs: tuple[Disc, ...] = field(default=())
    springs: tuple[PointSpring, ...] = field(default=())
    bearings: tuple[Bearing, ...] = field(default=())
    fixed: tuple[tuple[int, str], ...] = field(default=())

    def __post_init__(self) -> None:
        x = tuple(float(v) for v in self.node_x)
        object.__setattr__(self, "node_x", x)
        for name in ("sections", "discs", "springs", "bearings"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if len(x) < 2 or not all(math.isfinite(v) for v in x):
            raise DriveInputError(f"node_x must hold at least 2 finite values, got {self.node_x!r}")
        if len(self.sections) != len(x) - 1:
            raise DriveInputError(f"sections: need {len(x) - 1} (one per element), got {len(self.sections)}")
        for e, (sec, a, b) in enumerate(zip(self.sections, x[:-1], x[1:])):
            if not b > a:
                raise DriveInputError(f"node_x must be strictly increasing: node {e + 1} at {b} <= {a}")
            if not isinstance(sec, Section):
                raise DriveInputError(f"sections[{e}] is not a Section: {sec!r}")
            if abs(sec.length - (b - a)) > 1e-9 * (b - a):
                raise DriveInputError(f"sections[{e}].length = {sec.length} differs from the node "
                                      f"spacing {b - a} of element {e}")
        n = len(x)
        for kind, items, cls in (("discs", self.discs, Disc), ("springs", self.springs, PointSpring),
                                 ("bearings", self.bearings, Bearing)):
            for k, item in enumerate(items):
                if not isinstance(item, cls):
                    raise DriveInputError(f"{kind}[{k}] is not a {cls.__name__}: {item!r}")
                if not 0 <= item.node < n:
                    raise DriveInputError(f"{kind}[{k}].node = {item.node} out of range 0..{n - 1}")
        fixed = []
        for k, item in enumerate(self.fixed):
            try:
                node, name = item
            except (TypeError, ValueError):
                raise DriveInputError(f"fixed[{k}] = {item!r}: expected (node, coordinate name)") from None
            if name not in DOF_NAMES or isinstance(node, bool) or int(node) != node or not 0 <= node < n:
                raise DriveInputError(f"fixed[{k}] = {item!r}: expected (node in 0..{n - 1}, one of {DOF_NAMES})")
            if (int(node), name) not in fixed:
                fixed.append((int(node), name))
        object.__setattr__(self, "fixed", tuple(fixed))

    @classmethod
    def from_sections(cls, sections: Sequence[Section], discs: Sequence[Disc] = (),
                      springs: Sequence[PointSpring] = (), x0: float = 0.0, *,
                      bearings: Sequence[Bearing] = (), fixed: Sequence[tuple[int, str]] = ()) -> "Shaft":
        """Shaft whose node positions are x0 plus the cumulated section lengths."""
        lengths = [s.length for s in sections]
        node_x = tuple(np.concatenate([[x0], x0 + np.cumsum(lengths)]).tolist())
        return cls(node_x, tuple(sections), tuple(discs), tuple(springs), tuple(bearings), tuple(fixed))

    @property
    def n_nodes(self) -> int:
        return len(self.node_x)

    @property
    def free(self) -> np.ndarray:
        """Global indices of the coordinates that are not fixed, ascending."""
        gone = {dof(node, name) for node, name in self.fixed}
        return np.array([i for i in range(6 * self.n_nodes) if i not in gone], dtype=int)

    def matrices(self, speed: float = 0.0) -> ShaftMatrices:
        """Assemble M, K, G (unit spin) and D for all 6 n coordinates (nothing removed).

        Bearings enter K and D with their coefficients at ``speed`` (rad/s); without bearings the
        result does not depend on it.
        """
        base = self._base
        M, K, G, D = (a.copy() for a in (base.M, base.K, base.G, base.D))
        for bearing in self.bearings:
            kb, cb = bearing.coefficients(speed)
            idx = np.ix_([dof(bearing.node, "v"), dof(bearing.node, "w")],
                         [dof(bearing.node, "v"), dof(bearing.node, "w")])
            K[idx] += kb
            D[idx] += cb
        return ShaftMatrices(M, K, G, D)

    @cached_property
    def _base(self) -> ShaftMatrices:
        """Elements, discs and point springs (everything that does not depend on the speed)."""
        n = 6 * self.n_nodes
        M, K, G, D = (np.zeros((n, n)) for _ in range(4))
        for e, sec in enumerate(self.sections):
            idx = slice(6 * e, 6 * e + 12)
            me, ke = beam_matrices(sec)
            M[idx, idx] += me
            K[idx, idx] += ke
            G[idx, idx] += beam_gyroscopic_matrix(sec)
        for disc in self.discs:
            idx = slice(6 * disc.node, 6 * disc.node + 6)
            M[idx, idx] += disc.mass_matrix()
            G[idx, idx] += disc.gyroscopic_matrix()
        for spring in self.springs:
            idx = np.arange(6 * spring.node, 6 * spring.node + 6)
            K[idx, idx] += spring.stiffness
            D[idx, idx] += spring.damping
        return ShaftMatrices(M, K, G, D)

    def gyroscopic(self, spin: float) -> np.ndarray:
        """spin * G: the (6 n, 6 n) gyroscopic matrix at spin speed ``spin`` (rad/s, about +x)."""
        return spin * self.matrices().G

    def system(self, speed: float = 0.0) -> ShaftSystem:
        """M, D, G (unit spin), K at ``speed`` on the free coordinates."""
        if not (isinstance(speed, (int, float, np.floating)) and math.isfinite(speed) and speed >= 0.0):
            raise DriveInputError(f"speed = {speed!r} rad/s, expected a finite value >= 0")
        mats = self.matrices(speed)
        f = self.free
        sub = np.ix_(f, f)
        return ShaftSystem(float(speed), mats.M[sub], mats.D[sub], mats.G[sub], mats.K[sub], f,
                           6 * self.n_nodes)

    def _orbits(self, free: np.ndarray) -> tuple[list[tuple[int, int]], list[int], list[str]]:
        where = {int(g): i for i, g in enumerate(free)}
        pairs, nodes = [], []
        for node in range(self.n_nodes):
            iv, iw = dof(node, "v"), dof(node, "w")
            if iv in where and iw in where:
                pairs.append((where[iv], where[iw]))
                nodes.append(node)
        groups = [_GROUP[DOF_NAMES[int(g) % 6]] for g in free]
        return pairs, nodes, groups

    def modes(self, speed: float = 0.0, n_modes: int | None = None) -> Modes:
        """Oscillatory modes at spin ``speed`` (rad/s), ascending damped natural frequency.

        Shapes are on all 6 n coordinates (zero where fixed); ``kinds`` is "lateral", "axial",
        "torsion" or "coupled"; whirl from the orbits of the nodes whose v and w are free.
        """
        sysm = self.system(speed)
        pairs, nodes, groups = self._orbits(sysm.free)
        m = rotor_modes(sysm.M, sysm.D, sysm.G, sysm.K, sysm.speed, pairs, groups, nodes)
        if n_modes is not None:
            m = m.select(range(min(int(n_modes), len(m))))
        return Modes(m.speed, m.eigenvalues, sysm.expand(m.shapes), m.kappa, m.orbit_nodes, m.whirl, m.kinds,
                     m.n_rigid, m.n_overdamped)

    def campbell(self, speeds: Sequence[float], orders: Sequence[float] = (1.0,), n_modes: int = 6,
                 lines: Mapping[str, Callable[[float], float]] | None = None, lateral_only: bool = True,
                 refine: bool = True) -> Campbell:
        """Campbell diagram over ``speeds`` (rad/s) with the critical speeds for ``orders`` (k x speed)
        and any extra excitation ``lines`` (callables speed -> rad/s); branches followed by MAC.

        lateral_only: follow only modes whose kinetic energy is > 90 % lateral (the usual
        rotordynamic Campbell diagram); False: every oscillatory mode.
        """
        free = self.free
        pairs, _, groups = self._orbits(free)

        def at(speed: float):
            s = self.system(speed)
            return s.M, s.D, s.G, s.K

        keep = (lambda m: np.array([k == "lateral" for k in m.kinds], dtype=bool)) if lateral_only else None
        return campbell(at, speeds, orders, n_modes, lines, refine, pairs, groups, keep)
