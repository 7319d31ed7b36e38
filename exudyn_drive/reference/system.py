"""The equations the reference engine solves: eq. (27) (full) or eq. (38) (condensed).

M y'' + B y' + K y + Delta F(delta) c = f_c + s M(t),   delta = c^T y,

with K the stiffness with the linear mesh, Delta F the backlash correction of eq. (29) in
total coordinates (docs/model.md sect. 5), f_c the constant loads f_0, s the torque shape of eq.
(35) and M(t) the motor torque for t >= 0 (eq. 33-34). In each mesh regime the system is
linear: contact (Delta F = 0), gap (Delta F = -k_G delta: the mesh spring is gone) and back
flank (Delta F = k_G u_G: a constant load). For the condensed model y = x are the modal
coordinates of eq. (36) and every matrix is projected with the basis V.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse

from ..drive.excitation import ShortCircuitTorque
from ..drive.gear import BACK_FLANK, CONTACT, GAP, mesh_correction, mesh_correction_affine, mesh_correction_potential
from ..drive.model import DriveModel, static_state
from ..errors import DriveInputError
from .hermite import regime_scalar

MESH_MODELS = ("backlash", "linear")
# Above this fill a matrix is kept dense for products (measured: CSR products of the 187-DOF drive matrices,
# ~3 % non-zero, take ~3 us against ~7 us dense per step, and 2 against 6 ms on the 2001 samples of a run)
SPARSE_DENSITY = 0.25


def matvec_operator(A: np.ndarray):
    """A (dense or CSR, whichever is cheaper to multiply)."""
    A = np.asarray(A, dtype=float)
    if A.size >= 400 and np.count_nonzero(A) <= SPARSE_DENSITY * A.size:
        return scipy.sparse.csr_matrix(A)
    return A


def _per_sample(A, x: np.ndarray) -> np.ndarray:
    """x_t^T A x_t for the columns x_t of x (n, nt); A dense or CSR (x contiguous then: a CSR product with a
    strided view copies it, slower)."""
    return np.einsum("it,it->t", x, A @ x)


@dataclass(frozen=True, eq=False)
class PiecewiseLinearSystem:
    """A drive model in the form the reference solvers integrate (full or condensed)."""

    M: np.ndarray
    B: np.ndarray
    K: np.ndarray  # with the linear mesh
    c: np.ndarray  # delta = c^T y
    k_G: float
    b_G: float
    u_G: float
    f_const: np.ndarray
    load_shape: np.ndarray
    torque: ShortCircuitTorque
    backlash: bool
    y0: np.ndarray  # the static state before the fault
    basis: np.ndarray | None = None  # q = basis @ y for a condensed model
    f_static: np.ndarray | None = None  # the loads before the fault (steady torque and f_0)
    rigid_mode: np.ndarray | None = None  # the rolling of the drive chain in these coordinates

    @classmethod
    def from_model(cls, model: DriveModel, mesh: str = "backlash") -> "PiecewiseLinearSystem":
        """The full 187-DOF system of eq. (27)."""
        if mesh not in MESH_MODELS:
            raise DriveInputError(f"mesh = {mesh!r}: expected one of {MESH_MODELS}")
        return cls(M=model.M, B=model.B, K=model.K, c=model.mesh.c_G, k_G=model.mesh.k_G, b_G=model.mesh.b_G,
                   u_G=model.mesh.u_G, f_const=model.f0, load_shape=model.torque_shape, torque=model.torque,
                   backlash=mesh == "backlash", y0=model.static_state, f_static=model.f_static,
                   rigid_mode=model.rigid_mode)

    def condensed(self, V: np.ndarray) -> "PiecewiseLinearSystem":
        """Eq. (36)-(38): q = V x with M-orthonormal master modes V (n x m)."""
        if self.basis is not None or self.f_static is None or self.rigid_mode is None:
            raise ValueError("condensed(): needs a full system made by from_model()")
        Vt = V.T
        M, K, f_static = Vt @ self.M @ V, Vt @ self.K @ V, Vt @ self.f_static
        psi = Vt @ self.M @ self.rigid_mode
        return PiecewiseLinearSystem(M=M, B=Vt @ self.B @ V, K=K, c=Vt @ self.c,
                                     k_G=self.k_G, b_G=self.b_G, u_G=self.u_G, f_const=Vt @ self.f_const,
                                     load_shape=Vt @ self.load_shape, torque=self.torque, backlash=self.backlash,
                                     y0=static_state(M, K, f_static, psi), f_static=f_static, rigid_mode=psi,
                                     basis=V)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    def regime_of(self, delta: float) -> int:
        return regime_scalar(float(delta), self.u_G) if self.backlash else CONTACT

    def regime_matrices(self, regime: int) -> tuple[np.ndarray, np.ndarray]:
        """(K_r, f_r): the stiffness and constant load of one mesh regime."""
        if regime not in (CONTACT, GAP, BACK_FLANK):
            raise ValueError(f"regime {regime}: expected 0 (contact), 1 (gap) or 2 (back flank)")
        a, b = mesh_correction_affine(regime, self.k_G, self.u_G)  # Delta F = a delta + b (eq. 29)
        K = self.K + a * np.outer(self.c, self.c) if a else self.K
        return K, (self.f_const - b * self.c if b else self.f_const)

    def correction(self, delta: np.ndarray | float) -> np.ndarray:
        """Delta F(delta) of eq. (29) in total coordinates (zero for the linear mesh)."""
        d = np.asarray(delta, dtype=float)
        if not self.backlash:
            return np.zeros_like(d)
        return mesh_correction(d, self.k_G, self.u_G)

    def rhs_load(self, t: float | np.ndarray) -> np.ndarray:
        """f_c + s M(t) for t >= 0."""
        Mt = self.torque(t)
        return self.f_const[:, None] + np.multiply.outer(self.load_shape, Mt) if np.ndim(Mt) \
            else self.f_const + self.load_shape * Mt

    def energy_terms(self, t: np.ndarray, y: np.ndarray, yd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(E, P_in, P_d) at the samples: mechanical energy 1/2 y'^T M y' + 1/2 y^T K y + U(delta) (U the
        potential of Delta F), power of the loads (f_c + s M(t)) . y', power of the damping y'^T B y'
        (creep included: B holds it). For `analysis.divergence`."""
        M, B, K = self.operators
        if any(scipy.sparse.issparse(A) for A in (M, B, K)):
            y, yd = np.ascontiguousarray(y), np.ascontiguousarray(yd)
        with np.errstate(over="ignore", invalid="ignore"):
            E = 0.5 * _per_sample(M, yd) + 0.5 * _per_sample(K, y)
            if self.backlash:
                E = E + mesh_correction_potential(self.c @ y, self.k_G, self.u_G)
            P_in = self.f_const @ yd + np.asarray(self.torque(t), dtype=float) * (self.load_shape @ yd)
            P_d = _per_sample(B, yd)
        return E, P_in, P_d

    @cached_property
    def operators(self) -> tuple:
        """M, B, K for products (`matvec_operator`: CSR where sparse), built once per system."""
        return tuple(matvec_operator(A) for A in (self.M, self.B, self.K))

    def full(self, y: np.ndarray) -> np.ndarray:
        """Physical coordinates q from the system's coordinates (identity for the full model)."""
        return y if self.basis is None else self.basis @ y
