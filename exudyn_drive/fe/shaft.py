"""Assembly of a shaft from Rayleigh beam elements, rigid discs and point springs to ground.

Global coordinates: 6 per node, node k owns indices 6 k ... 6 k + 5 in the order
``DOF_NAMES = ("u", "v", "w", "phi", "theta", "psi")`` (see :mod:`exudyn_drive.fe.beam`).
Equations of motion: ``M q'' + (D + Omega G) q' + K q = f`` with spin speed Omega about +x
(standard rotor FE assembly, Nelson & McVaugh 1976; Friswell et al. 2010, ch. 5).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

import numpy as np

from .beam import Section, beam_gyroscopic_matrix, rayleigh_beam_matrices
from .rigid import Disc

DOF_NAMES: tuple[str, ...] = ("u", "v", "w", "phi", "theta", "psi")


def dof(node: int, name: str) -> int:
    """Global index 6 * node + k of coordinate ``name`` (one of DOF_NAMES) of ``node``."""
    if name not in DOF_NAMES:
        raise ValueError(f"name must be one of {DOF_NAMES}, got {name!r}")
    if int(node) != node or node < 0:
        raise ValueError(f"node must be a non-negative integer, got {node!r}")
    return 6 * int(node) + DOF_NAMES.index(name)


def _six(name: str, values: Sequence[float]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if len(out) != 6 or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be 6 finite values on {DOF_NAMES}, got {values!r}")
    return out


@dataclass(frozen=True)
class PointSpring:
    """Diagonal spring (N/m, N m/rad) and damper to ground on the 6 coordinates of ``node``."""

    node: int
    stiffness: tuple[float, ...]
    damping: tuple[float, ...] = (0.0,) * 6

    def __post_init__(self) -> None:
        if int(self.node) != self.node or self.node < 0:
            raise ValueError(f"node must be a non-negative integer, got {self.node!r}")
        object.__setattr__(self, "stiffness", _six("stiffness", self.stiffness))
        object.__setattr__(self, "damping", _six("damping", self.damping))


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
            raise ValueError(f"node {node!r} out of range 0..{self.n_nodes - 1}")
        return dof(node, name)


@dataclass(frozen=True)
class Shaft:
    """Shaft on nodes ``node_x`` (m, strictly increasing), one Section per element.

    ``Section.length`` must equal the node spacing (relative tolerance 1e-9); use
    :meth:`from_sections` to derive ``node_x`` from the section lengths instead.
    Disc and spring nodes are 0-based indices into ``node_x``.
    """

    node_x: tuple[float, ...]
    sections: tuple[Section, ...]
    discs: tuple[Disc, ...] = field(default=())
    springs: tuple[PointSpring, ...] = field(default=())

    def __post_init__(self) -> None:
        x = tuple(float(v) for v in self.node_x)
        object.__setattr__(self, "node_x", x)
        object.__setattr__(self, "sections", tuple(self.sections))
        object.__setattr__(self, "discs", tuple(self.discs))
        object.__setattr__(self, "springs", tuple(self.springs))
        if len(x) < 2 or not all(math.isfinite(v) for v in x):
            raise ValueError(f"node_x must hold at least 2 finite values, got {self.node_x!r}")
        if len(self.sections) != len(x) - 1:
            raise ValueError(f"sections: need {len(x) - 1} (one per element), got {len(self.sections)}")
        for e, (sec, a, b) in enumerate(zip(self.sections, x[:-1], x[1:])):
            if not b > a:
                raise ValueError(f"node_x must be strictly increasing: node {e + 1} at {b} <= {a}")
            if not isinstance(sec, Section):
                raise ValueError(f"sections[{e}] is not a Section: {sec!r}")
            if abs(sec.length - (b - a)) > 1e-9 * (b - a):
                raise ValueError(f"sections[{e}].length = {sec.length} differs from the node "
                                 f"spacing {b - a} of element {e}")
        n = len(x)
        for kind, items in (("discs", self.discs), ("springs", self.springs)):
            for k, item in enumerate(items):
                if not 0 <= item.node < n:
                    raise ValueError(f"{kind}[{k}].node = {item.node} out of range 0..{n - 1}")

    @classmethod
    def from_sections(cls, sections: Sequence[Section], discs: Sequence[Disc] = (),
                      springs: Sequence[PointSpring] = (), x0: float = 0.0) -> "Shaft":
        """Shaft whose node positions are x0 plus the cumulated section lengths."""
        lengths = [s.length for s in sections]
        node_x = tuple(np.concatenate([[x0], x0 + np.cumsum(lengths)]).tolist())
        return cls(node_x, tuple(sections), tuple(discs), tuple(springs))

    @property
    def n_nodes(self) -> int:
        return len(self.node_x)

    def matrices(self) -> ShaftMatrices:
        """Assemble M, K, G (unit spin) and D for all 6 n coordinates (nothing constrained)."""
        n = 6 * self.n_nodes
        M, K, G, D = (np.zeros((n, n)) for _ in range(4))
        for e, sec in enumerate(self.sections):
            idx = slice(6 * e, 6 * e + 12)
            me, ke = rayleigh_beam_matrices(sec)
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
