"""Modal analysis: undamped modes of eq. (37), damped complex eigenvalues of eq. (27), labels.

A mode is labelled by where its kinetic energy sits: the subsystem (rotor, gearbox wheel,
stator, hollow shaft, wheelset) and the kind of motion (torsion, bending y, bending z, axial;
for the stator its six rigid motions). Torsion shared by the rotor and the parts behind the
mesh is "drive-chain torsion".
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from ..drive import dofs
from ..drive.model import DriveModel

_SHAFT_MOTION = {"u": "axial", "v": "bending y", "psi": "bending y", "w": "bending z", "theta": "bending z",
                 "phi": "torsion"}
_STATOR_MOTION = {"u": "lateral", "v": "vertical", "w": "longitudinal", "phi": "torsion", "theta": "yaw",
                  "psi": "pitch"}
_BLOCK_LABEL = {"rotor": "rotor", "gearbox_wheel": "gearbox wheel", "stator": "stator",
                "hollow_shaft": "hollow shaft", "wheelset": "wheelset"}
_CHAIN = ("rotor", "gearbox_wheel", "hollow_shaft", "wheelset")


def _coordinate_groups() -> list[tuple[str, str]]:
    """(block, motion) of every coordinate, in the order of eq. (5)."""
    out = []
    for b in dofs.BLOCKS:
        for node in b.nodes:
            if node == 19:
                out.append((b.name, "torsion"))
                continue
            table = _STATOR_MOTION if b.name == "stator" else _SHAFT_MOTION
            out += [(b.name, table[c]) for c in dofs.COMPONENTS]
    return out


GROUPS = _coordinate_groups()


def energy_shares(M: np.ndarray, shape: np.ndarray) -> dict[tuple[str, str], float]:
    """Share of the modal kinetic energy per (block, motion); sums to 1."""
    e = np.real(np.conj(shape) * (M @ shape))
    e = np.clip(e, 0.0, None)
    total = e.sum()
    shares: dict[tuple[str, str], float] = {}
    for g, ei in zip(GROUPS, e):
        shares[g] = shares.get(g, 0.0) + ei / total
    return shares


def label(M: np.ndarray, shape: np.ndarray) -> str:
    """A short name of the mode shape, e.g. 'stator torsion', 'drive-chain torsion'."""
    shares = energy_shares(M, shape)
    torsion = {b: shares.get((b, "torsion"), 0.0) for b in _CHAIN}
    if sum(torsion.values()) > 0.5 and sum(v > 0.15 for v in torsion.values()) >= 2:
        main = "drive-chain torsion"
        rest = {k: v for k, v in shares.items() if not (k[0] in _CHAIN and k[1] == "torsion")}
        lead = sum(torsion.values())
    else:
        (b, mo), lead = max(shares.items(), key=lambda kv: kv[1])
        main = f"{_BLOCK_LABEL[b]} {mo}"
        rest = {k: v for k, v in shares.items() if k != (b, mo)}
    if lead < 0.6 and rest:
        (b2, m2), v2 = max(rest.items(), key=lambda kv: kv[1])
        if v2 > 0.2:
            main += f" + {_BLOCK_LABEL[b2]} {m2}"
    return main


@dataclass(frozen=True)
class UndampedModes:
    """Eigenpairs of eq. (37), M-orthonormal shapes (columns), frequencies in Hz."""

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    labels: tuple[str, ...]
    n_rigid: int


@dataclass(frozen=True)
class DampedMode:
    eigenvalue: complex  # 1/s
    label: str

    @property
    def re_hz(self) -> float:
        return self.eigenvalue.real / (2 * np.pi)

    @property
    def im_hz(self) -> float:
        return self.eigenvalue.imag / (2 * np.pi)

    @property
    def zeta(self) -> float:
        a = abs(self.eigenvalue)
        return -self.eigenvalue.real / a if a > 0 else 0.0

    @property
    def oscillatory(self) -> bool:
        """A complex pair that oscillates: Im > 0 and a damping ratio below OVERDAMPED_ZETA."""
        return self.eigenvalue.imag > 1e-9 * max(1.0, abs(self.eigenvalue)) and self.zeta < OVERDAMPED_ZETA


# A complex pair damped by more than this counts as overdamped: with the gyroscopic terms on, pairs of the
# heavily damped modes above about 30 kHz (the proportional damping beta K gives zeta near 1 there) merge
# into complex pairs of a few Hz with zeta = 1 - 1e-8. Without gyroscopic terms none lies above 0.999.
OVERDAMPED_ZETA = 0.999
RIGID_TOL_HZ = 1e-3  # a mode below 1 mHz is a rigid-body mode (the next is near 1 Hz or above)


def undamped_modes(model: DriveModel, M: np.ndarray | None = None, K: np.ndarray | None = None) -> UndampedModes:
    """Solve K v = omega^2 M v (eq. 37) for all modes, ascending."""
    M = model.M if M is None else M
    K = model.K if K is None else K
    w2, V = sl.eigh(K, M)
    f = np.sign(w2) * np.sqrt(np.abs(w2)) / (2 * np.pi)
    n_rigid = int(np.sum(np.abs(f) < RIGID_TOL_HZ))
    labels = tuple("rigid: rolling of the drive chain" if abs(fi) < RIGID_TOL_HZ else label(M, V[:, i])
                   for i, fi in enumerate(f))
    return UndampedModes(f, V, labels, n_rigid)


def damped_modes(model: DriveModel, M: np.ndarray | None = None, B: np.ndarray | None = None,
                 K: np.ndarray | None = None) -> list[DampedMode]:
    """Eigenvalues of (27), one per conjugate pair (Im >= 0), real ones first, then by Im.

    Solved in the undamped modal basis q = V x with the scaled state y = [Omega x, x'], so
    that A = [[0, Omega], [-Omega, -V^T B V]] has a norm of the largest eigenfrequency rather
    than of M^-1 K (1e12 here): the low eigenvalues come out with a relative error near 1e-13.
    """
    M = model.M if M is None else M
    B = model.B if B is None else B
    K = model.K if K is None else K
    shapes = damped_shapes(M, B, K)
    modes = []
    for lk, v in shapes:
        if abs(lk) < 2 * np.pi * RIGID_TOL_HZ:
            name = "rigid: rolling of the drive chain"
        elif not DampedMode(lk, "").oscillatory:
            name = "overdamped: " + label(M, v)
        else:
            name = label(M, v)
        modes.append(DampedMode(lk, name))
    modes.sort(key=lambda m: (m.oscillatory, abs(m.eigenvalue.imag) if m.oscillatory else abs(m.eigenvalue)))
    return modes


def damped_shapes(M: np.ndarray, B: np.ndarray, K: np.ndarray) -> list[tuple[complex, np.ndarray]]:
    """(eigenvalue, velocity shape q') of M q'' + B q' + K q = 0, one per pair (Im >= 0)."""
    w2, V = sl.eigh(K, M)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    # a rigid mode's omega^2 comes out as round-off (+-1e-10, depending on BLAS threading);
    # its square root would split the double eigenvalue 0 into a complex pair of size 1e-4 1/s
    omega[np.abs(w2) < (2 * np.pi * RIGID_TOL_HZ) ** 2] = 0.0
    n = len(omega)
    Bm = V.T @ B @ V
    A = np.block([[np.zeros((n, n)), np.diag(omega)], [-np.diag(omega), -Bm]])
    lam, X = sl.eig(A)
    out = []
    for k in range(2 * n):
        lk = complex(lam[k])
        if lk.imag < -1e-9 * max(1.0, abs(lk)):
            continue
        out.append((lk, V @ X[n:, k]))
    return out


def lowest_oscillatory(modes: list[DampedMode]) -> DampedMode:
    return min((m for m in modes if m.oscillatory), key=lambda m: m.eigenvalue.imag)


def modes_report(model: DriveModel) -> dict:
    """The `exudyn-drive modes --json` object."""
    und = undamped_modes(model)
    dam = damped_modes(model)
    low = lowest_oscillatory(dam)
    return {
        "n_dof": dofs.N_DOF,
        "blocks": dofs.block_sizes(),
        "operating_point": {"s0": model.s0, "speed_kmh": model.speed * 3.6, "N0": model.params.operating_point.N0},
        "parameters": model.params.meta.name,
        "rigid_body_modes": und.n_rigid,
        "undamped_hz": [float(f) for f in und.frequencies_hz],
        "undamped_labels": list(und.labels),
        "damped": [{"re_hz": m.re_hz, "im_hz": m.im_hz, "zeta": m.zeta, "label": m.label} for m in dam],
        "lowest_oscillatory": {"re_hz": low.re_hz, "im_hz": low.im_hz, "zeta": low.zeta, "label": low.label},
        "max_real_part_hz": max(m.re_hz for m in dam if not m.label.startswith("rigid")),
    }
