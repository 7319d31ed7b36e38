"""The choices of how the drive is built in Exudyn, checked once."""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import DriveInputError

MESH_MODELS = ("backlash", "linear")
MESH_LAWS = ("symbolic", "python")
CREEP_MODELS = ("linear", "nonlinear")
RIGID_MODELS = ("linear", "rigid")
BODY_MODELS = ("full", "craig_bampton", "ffrf")
CB_MODES_DEFAULT = 8  # fixed-interface modes per body (the lowest are about 4.6 kHz for the rotor)


@dataclass(frozen=True)
class BuildOptions:
    """How each part of the drive becomes Exudyn items.

    mesh: "backlash" (three-regime law, eq. 28-29) or "linear" (k_G delta for every delta);
    mesh_law: "symbolic" (compiled law on an auxiliary coordinate, fast) or "python" (user function);
    creep: "linear" (eq. 22-24) or "nonlinear" (the full mu(s, v) of eq. 18-20);
    stator, rings: "linear" (small-rotation rigid bodies, the paper's kinematics) or "rigid"
    (`ObjectRigidBody`, finite rotations); bodies: "full" (one node per FE node), "craig_bampton"
    (coupling nodes physical, ``cb_modes`` fixed-interface modes per body: an int, None = all, or a
    dict body name -> int) or "ffrf" (the drive rolling with finite rotations: FFRF shafts, rigid
    rings, wheel and stator, multibody/ffrf/; ``ffrf_modes``: component modes per body, an int, a dict
    or None for the defaults; stator and rings are then always finite-rotation bodies); sparse: FE matrices as sparse matrices; torque, static_loads: include the
    short-circuit torque and the constant creep loads f_0 (off for a pure linearization).
    """

    mesh: str = "backlash"
    mesh_law: str = "symbolic"
    creep: str = "linear"
    stator: str = "linear"
    rings: str = "linear"
    bodies: str = "full"
    cb_modes: int | None | dict = CB_MODES_DEFAULT
    ffrf_modes: int | None | dict = None
    sparse: bool = True
    torque: bool = True
    static_loads: bool = True

    def __post_init__(self) -> None:
        for name, allowed in (("mesh", MESH_MODELS), ("mesh_law", MESH_LAWS), ("creep", CREEP_MODELS),
                              ("stator", RIGID_MODELS), ("rings", RIGID_MODELS), ("bodies", BODY_MODELS)):
            value = getattr(self, name)
            if value not in allowed:
                raise DriveInputError(f"{name} = {value!r}: expected one of {allowed}")
