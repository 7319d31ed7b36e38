"""The drive at one operating point: components, assembled matrices of eq. (27), static state.

One description, two engines: `DriveModel` holds the components (flexible bodies, rigid
bodies, couplings, gear mesh, creep contacts, motor torque) that the Exudyn engine turns into
items, and the plain matrices M, B_Sigma, K (linear mesh) that the reference engine uses.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ..errors import DriveInputError
from ..parameters.checks import s0_outside, speed_outside
from ..parameters.schema import DriveParameters
from . import dofs
from .couplings import Coupling, all_couplings
from .creep import AdhesionLaw, CreepContact, adhesion_law
from .excitation import ShortCircuitTorque, torque_load_shape
from .gear import GearMesh
from .geometry import DriveGeometry
from .subsystems import (CoordinateMass, FlexibleBody, InertiaCoupling, RigidBody, SpinningInertia,
                         coordinate_masses, flexible_bodies, gyroscopic_matrix, inertia_couplings, mass_matrix, place,
                         rigid_bodies, spinning_inertias)


def static_state(M: np.ndarray, K: np.ndarray, f: np.ndarray, rigid_mode: np.ndarray) -> np.ndarray:
    """K y = f on the complement of the rigid mode (psi^T M y = 0), docs/model.md sect. 8."""
    n = M.shape[0]
    Mpsi = M @ rigid_mode
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = K
    A[:n, n] = Mpsi
    A[n, :n] = Mpsi
    return np.linalg.solve(A, np.concatenate([f, [0.0]]))[:n]


@dataclass(frozen=True, eq=False)
class DriveModel:
    """The wheelset drive linearized at (s0, v, N0), eq. (27)."""

    params: DriveParameters
    s0: float
    speed: float  # m/s
    geometry: DriveGeometry
    bodies: tuple[FlexibleBody, ...]
    rigid: tuple[RigidBody, ...]
    masses: tuple[CoordinateMass, ...]
    spinning: tuple[SpinningInertia, ...]
    inertia_couplings: tuple[InertiaCoupling, ...]
    couplings: tuple[Coupling, ...]
    mesh: GearMesh
    contacts: tuple[CreepContact, CreepContact]
    torque: ShortCircuitTorque
    law: AdhesionLaw

    @classmethod
    def build(cls, params: DriveParameters, s0: float | None = None, speed: float | None = None,
              phase: float | str | None = None) -> "DriveModel":
        """Assemble the drive at the parameters' operating point, or at (s0, speed [m/s])."""
        op = params.operating_point
        s0 = op.s0 if s0 is None else float(s0)
        speed = op.speed if speed is None else float(speed)
        ad = params.adhesion
        if s0_outside(ad, s0):
            raise DriveInputError(f"s0 = {s0}: {s0_outside(ad, s0)}")
        if speed_outside(ad, speed):
            raise DriveInputError(f"speed = {speed * 3.6:g} km/h: {speed_outside(ad, speed)}")
        if s0 != op.s0 or speed != op.speed:
            params = replace(params, operating_point=replace(op, s0=s0, speed=speed))
        geom = DriveGeometry.from_parameters(params)
        law = adhesion_law(params)
        contacts = tuple(CreepContact.from_parameters(params, n, law) for n in dofs.WHEEL_NODES)
        return cls(params=params, s0=s0, speed=speed, geometry=geom, bodies=flexible_bodies(params),
                   rigid=rigid_bodies(params), masses=coordinate_masses(params), spinning=spinning_inertias(params),
                   inertia_couplings=inertia_couplings(params), couplings=tuple(all_couplings(params, geom)),
                   mesh=GearMesh.from_parameters(params.gear, geom),
                   contacts=contacts, torque=ShortCircuitTorque.from_parameters(params, contacts[0].mu0, phase),
                   law=law)

    def with_switches(self, **switches: bool) -> "DriveModel":
        """This drive at its operating point with the data's ``[model]`` switches set as given
        (``gyroscopic``, ``shear``, ``gearbox_wheel_coupling``); itself if they already are."""
        p = self.params
        if all(getattr(p.model, k) == v for k, v in switches.items()):
            return self
        return DriveModel.build(replace(p, model=replace(p.model, **switches)), s0=self.s0, speed=self.speed,
                                phase=self.torque.phase)

    # ---- matrices of eq. (4) and (27) ----
    @cached_property
    def M(self) -> np.ndarray:
        """Global mass matrix, eq. (4)."""
        return mass_matrix(self.params)

    @cached_property
    def K_subsystems(self) -> np.ndarray:
        """diag[K_RM, 0, 0, K_H, K_W] of eq. (4); K_RM holds the packet and copper-bar springs."""
        K = sum(place(b)[1] for b in self.bodies)
        for c in self.couplings:
            if c.subsystem == "rotor":
                K = K + c.stiffness_matrix(self.geometry)
        return K

    @cached_property
    def B_subsystems(self) -> np.ndarray:
        """diag[beta_RM K_RM, 0, 0, beta_H K_H, beta_W K_W] (paper, sect. 4)."""
        B = np.zeros_like(self.M)
        for b in self.bodies:
            B += b.beta * place(b)[1]
        for c in self.couplings:
            if c.subsystem == "rotor":
                B += c.damping_matrix(self.geometry)
        return B

    @cached_property
    def K_couplings(self) -> np.ndarray:
        """K_RM,S + K_S,BF + K_DS + K_CC + journals + track (everything but the mesh)."""
        return sum(c.stiffness_matrix(self.geometry) for c in self.couplings if c.subsystem != "rotor")

    @cached_property
    def B_couplings(self) -> np.ndarray:
        return sum(c.damping_matrix(self.geometry) for c in self.couplings if c.subsystem != "rotor")

    @cached_property
    def B_ad(self) -> np.ndarray:
        """Creep damping of eq. (25)-(26): B_bar_ad on the wheel nodes 28 and 30."""
        B = np.zeros_like(self.M)
        for c in self.contacts:
            s = dofs.node_start(c.node)
            B[s:s + 6, s:s + 6] += c.B_bar
        return B

    @cached_property
    def K(self) -> np.ndarray:
        """Stiffness of (27) and (37) with the linear mesh K_P,G = k_G c_G c_G^T."""
        return self.K_subsystems + self.K_couplings + self.mesh.stiffness_matrix

    @cached_property
    def K_without_mesh(self) -> np.ndarray:
        return self.K_subsystems + self.K_couplings

    @cached_property
    def G(self) -> np.ndarray:
        """The gyroscopic matrix Omega G at the operating spins (docs/model.md sect. 16); zero when the data
        switch ``model.gyroscopic`` is off (the paper has none)."""
        if not self.params.model.gyroscopic:
            return np.zeros_like(self.M)
        return gyroscopic_matrix(self.params)

    @cached_property
    def B(self) -> np.ndarray:
        """B_Sigma(s0, v) of eq. (27) and (38): structure, couplings, mesh and creep, plus the gyroscopic
        Omega G when ``model.gyroscopic`` is on (skew-symmetric: it does no work)."""
        B = self.B_subsystems + self.B_couplings + self.mesh.damping_matrix + self.B_ad
        return B + self.G if self.params.model.gyroscopic else B

    # ---- loads ----
    @cached_property
    def f0(self) -> np.ndarray:
        """Static creep forces of eq. (26) as the drive feels them: without the wheel loads N0
        (`CreepContact.applied_static_load`). ``f0_paper`` keeps them."""
        f = np.zeros(dofs.N_DOF)
        for c in self.contacts:
            s = dofs.node_start(c.node)
            f[s:s + 6] += c.applied_static_load
        return f

    @cached_property
    def f0_paper(self) -> np.ndarray:
        f = np.zeros(dofs.N_DOF)
        for c in self.contacts:
            s = dofs.node_start(c.node)
            f[s:s + 6] += c.f0_bar
        return f

    @cached_property
    def torque_shape(self) -> np.ndarray:
        """f_M(t) = M(t) torque_shape, eq. (35)."""
        return torque_load_shape()

    def load(self, t: float | np.ndarray) -> np.ndarray:
        """Right-hand side f_M(t) + f_0 of eq. (27); (187,) or (187, nt)."""
        Mt = self.torque(t)
        return np.multiply.outer(self.torque_shape, Mt) + (self.f0[:, None] if np.ndim(Mt) else self.f0)

    @cached_property
    def f_static(self) -> np.ndarray:
        """The steady loads before the fault: motor torque M(s0, v) and the creep forces f_0."""
        return self.torque.M_steady * self.torque_shape + self.f0

    # ---- rigid-body mode and static state (docs/model.md sect. 8) ----
    @cached_property
    def rigid_mode(self) -> np.ndarray:
        """The rolling of the drive chain, M-normalized: rotor phi = 1, the rest phi = r_P / r_G."""
        psi = np.zeros(dofs.N_DOF)
        ratio = self.params.gear.r_P / self.params.gear.r_G
        for node in range(1, 19):
            psi[dofs.index(f"phi_{node}")] = 1.0
        for node in (19, *dofs.HOLLOW_NODES, *dofs.WHEELSET_NODES):
            psi[dofs.index(f"phi_{node}")] = ratio
        return psi / np.sqrt(psi @ self.M @ psi)

    @cached_property
    def static_state(self) -> np.ndarray:
        """q_st: K q = f_static on the complement of the rigid mode (psi^T M q = 0)."""
        return static_state(self.M, self.K, self.f_static, self.rigid_mode)

    @property
    def on_falling_branch(self) -> bool:
        """True where mu'(s0) < 0: negative creep damping b11 (allowed; the drive may be unstable)."""
        return self.contacts[0].b11 < 0

    @property
    def delta_static(self) -> float:
        """Static mesh deformation delta_st = c_G^T q_st (> 0 under traction)."""
        return float(self.mesh.c_G @ self.static_state)

    @property
    def coordinate_names(self) -> list[str]:
        return dofs.coordinate_names()
