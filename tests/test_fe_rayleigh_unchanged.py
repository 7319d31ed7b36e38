"""The default Section (Rayleigh element) keeps its matrices bit for bit, so the drive's numbers do not move.

Two references: the Rayleigh formulas as the element had them before the Timoshenko element was
added (typed in below), and SHA-256 digests of the drive's three shaft bodies (M, K, G, D bytes)
recorded with that earlier code on the default data.
"""
from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest

from exudyn_drive.drive import subsystems
from exudyn_drive.fe import Material, Section, Shaft, beam_gyroscopic_matrix, beam_matrices
from exudyn_drive.parameters import load_parameters

_AX, _TO, _XY, _XZ = [0, 6], [3, 9], [1, 5, 7, 11], [2, 4, 8, 10]
_FLIP = np.diag([1.0, -1.0, 1.0, -1.0])


def _old_rayleigh(sec: Section) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The earlier element: Przemieniecki's Hermite stiffness, consistent and rotary mass, G."""
    L, mat = sec.length, sec.material
    A, I, J, rho = sec.area, sec.second_moment, sec.polar_moment, mat.density
    bar_k = np.array([[1.0, -1.0], [-1.0, 1.0]]) / L
    bar_m = np.array([[2.0, 1.0], [1.0, 2.0]]) * L / 6.0
    k = np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                  [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]], dtype=float)
    mt = np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                   [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]], dtype=float)
    mr = np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
                   [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]], dtype=float)
    kb = mat.E * I / L**3 * k
    mb = rho * A * L / 420.0 * mt + rho * I / (30.0 * L) * mr
    M, K, G = (np.zeros((12, 12)) for _ in range(3))
    K[np.ix_(_AX, _AX)] = mat.E * A * bar_k
    M[np.ix_(_AX, _AX)] = rho * A * bar_m
    K[np.ix_(_TO, _TO)] = mat.G * J * bar_k
    M[np.ix_(_TO, _TO)] = rho * J * bar_m
    K[np.ix_(_XY, _XY)] = kb
    M[np.ix_(_XY, _XY)] = mb
    K[np.ix_(_XZ, _XZ)] = _FLIP @ kb @ _FLIP
    M[np.ix_(_XZ, _XZ)] = _FLIP @ mb @ _FLIP
    block = 2.0 * rho * I / (30.0 * L) * mr @ _FLIP
    G[np.ix_(_XY, _XZ)] = block
    G[np.ix_(_XZ, _XY)] = -block.T
    return M, K, G


def _drive_sections() -> list[Section]:
    p = load_parameters()
    return [dataclasses.replace(sec, shear=False) for body in subsystems.flexible_bodies(p)
            for sec in body.shaft.sections]


@pytest.mark.parametrize("sec", _drive_sections() + [Section(0.25, 0.05, Material(211e9, 81.2e9, 7810.0)),
                                                     Section(0.3, 0.05, Material(210e9, 80e9, 7850.0), 0.03)])
def test_default_section_matrices_bit_identical_to_the_earlier_formulas(sec: Section) -> None:
    M, K = beam_matrices(sec)
    M0, K0, G0 = _old_rayleigh(sec)
    np.testing.assert_array_equal(M, M0)
    np.testing.assert_array_equal(K, K0)
    np.testing.assert_array_equal(beam_gyroscopic_matrix(sec), G0)


# recorded on the default data with the code before the Timoshenko element existed
_DIGESTS = {
    "rotor": "d8a72722ff582331133fd2fa2a43c4afefaf445cc0f8ea096fc3c0fccf03f8e5",
    "hollow_shaft": "acfe0658532c0226bc3e3048365b7915de8f04b5534ea09e9004546769d33b7d",
    "wheelset": "9454d2059e5e5b91a8fffdf728fa25e57770c10143188eeef90ea9b19de8bc12",
}


def test_drive_shaft_matrices_unchanged_with_rayleigh_sections() -> None:
    p = load_parameters()
    for body in subsystems.flexible_bodies(p):
        shaft = body.shaft
        rayleigh = Shaft(shaft.node_x, tuple(dataclasses.replace(s, shear=False) for s in shaft.sections),
                         shaft.discs, shaft.springs)
        m = rayleigh.matrices()
        digest = hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in (m.M, m.K, m.G, m.D)))
        assert digest.hexdigest() == _DIGESTS[body.name], body.name
