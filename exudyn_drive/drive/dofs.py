"""The 187 generalized coordinates of the drive (paper, Tab. 1 and eq. 3, 5).

Nodes 1-18 rotor RM (shaft 1-16, rings 17, 18), 19 gearbox wheel (torsion phi_19 only),
20 stator S, 21-25 hollow shaft H, 26-32 wheelset W. Each full node carries
q_i = [u_i, v_i, w_i, phi_i, theta_i, psi_i] in its own frame.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import DriveInputError

COMPONENTS = ("u", "v", "w", "phi", "theta", "psi")


@dataclass(frozen=True)
class Block:
    name: str
    nodes: tuple[int, ...]
    size: int
    start: int  # 0-based global index of the first coordinate


BLOCKS: tuple[Block, ...] = (
    Block("rotor", tuple(range(1, 19)), 108, 0),
    Block("gearbox_wheel", (19,), 1, 108),
    Block("stator", (20,), 6, 109),
    Block("hollow_shaft", tuple(range(21, 26)), 30, 115),
    Block("wheelset", tuple(range(26, 33)), 42, 145),
)
N_DOF = 187
ROTOR_SHAFT_NODES = tuple(range(1, 17))
PACKET_NODES = (6, 7, 8, 9, 10)
RING_NODES = (17, 18)
HOLLOW_NODES = tuple(range(21, 26))
WHEELSET_NODES = tuple(range(26, 33))
WHEEL_NODES = (28, 30)
JOURNAL_NODES = (27, 31)


def block_of(node: int) -> Block:
    for b in BLOCKS:
        if node in b.nodes:
            return b
    raise DriveInputError(f"node {node}: expected a node number 1-32 (paper, Tab. 1)")


def node_start(node: int) -> int:
    """Global 0-based index of u_node (phi_19 for node 19)."""
    b = block_of(node)
    return b.start if node == 19 else b.start + 6 * b.nodes.index(node)


def node_of_index(i: int) -> int:
    """Paper node owning the 0-based global index i."""
    for b in BLOCKS:
        if b.start <= i < b.start + b.size:
            return 19 if b.name == "gearbox_wheel" else b.nodes[(i - b.start) // 6]
    raise ValueError(f"index {i}: expected 0 <= i < {N_DOF}")


def node_indices(node: int) -> range:
    """The 0-based global indices of a node's coordinates (one for node 19, six otherwise)."""
    s = node_start(node)
    return range(s, s + (1 if node == 19 else 6))


def index(name: str) -> int:
    """Global 0-based index of a coordinate named like ``phi_19`` or ``v_28``."""
    try:
        comp, node_s = name.rsplit("_", 1)
        node = int(node_s)
    except ValueError:
        raise DriveInputError(f"coordinate {name!r}: expected a name like 'v_28' or 'phi_19'") from None
    if node == 19:
        if comp != "phi":
            raise DriveInputError(f"coordinate {name!r}: the gearbox wheel has only phi_19")
        return node_start(19)
    if comp not in COMPONENTS:
        raise DriveInputError(f"coordinate {name!r}: expected one of {COMPONENTS} before the node number")
    return node_start(node) + COMPONENTS.index(comp)


def coordinate_names() -> list[str]:
    """The 187 names in the order of eq. (5)."""
    names: list[str] = []
    for b in BLOCKS:
        for node in b.nodes:
            names += ["phi_19"] if node == 19 else [f"{c}_{node}" for c in COMPONENTS]
    return names


def block_sizes() -> dict[str, int]:
    return {b.name: b.size for b in BLOCKS}
