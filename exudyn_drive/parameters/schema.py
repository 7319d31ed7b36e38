"""The drive's parameters as frozen dataclasses, SI units inside.

Every field carries its SI unit and its check in the dataclass metadata; the loader
(`load.py`) converts the file's units and applies the checks. Field names follow the
paper (`k_G`, `u_G`, `r_P`); the values and their sources: docs/parameters.md.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

Vec3 = tuple[float, float, float]


def p(unit: str, check: str = "positive", **extra: Any) -> Any:
    """A scalar parameter field with its SI unit and its check.

    check: ``positive`` (> 0), ``nonnegative`` (>= 0), ``any`` (finite), ``fraction`` (0..1),
    ``angle`` (within +-90 deg), ``vec3`` (3 finite numbers), ``list`` (finite numbers),
    ``list_positive``, ``choice`` (a string from ``choices``).
    """
    return field(metadata={"unit": unit, "check": check, **extra})


@dataclass(frozen=True)
class Meta:
    name: str = field(metadata={"unit": "", "check": "string"})
    description: str = field(metadata={"unit": "", "check": "string"})


@dataclass(frozen=True)
class ModelOptions:
    """Which physics the model includes beyond the paper's."""

    gyroscopic: bool = field(metadata={"unit": "", "check": "bool"})
    shear: bool = field(metadata={"unit": "", "check": "bool"})
    gearbox_wheel_coupling: bool = field(metadata={"unit": "", "check": "bool"})


@dataclass(frozen=True)
class OperatingPoint:
    s0: float = p("-", "creepage")
    speed: float = p("m/s")
    N0: float = p("N")


@dataclass(frozen=True)
class WheelRail:
    r: float = p("m")
    a: float = p("m")
    b: float = p("m")
    G: float = p("Pa")
    C11: float = p("-")
    C22: float = p("-")
    C23: float = p("-")
    C33: float = p("-")


@dataclass(frozen=True)
class PolachSet:
    k_A: float = p("-")
    k_S: float = p("-")
    mu_0: float = p("-")
    A: float = p("-", "fraction")
    B: float = p("s/m", "nonnegative")


@dataclass(frozen=True)
class Adhesion:
    model: str = field(metadata={"unit": "", "check": "choice", "choices": ("polach",)})
    condition: str = field(metadata={"unit": "", "check": "choice", "choices": ("dry", "wet")})
    speed_min: float = p("m/s")
    speed_max: float = p("m/s")
    creepage_max: float = p("-", "creepage")
    dry: PolachSet
    wet: PolachSet

    @property
    def active(self) -> PolachSet:
        return self.dry if self.condition == "dry" else self.wet


@dataclass(frozen=True)
class Track:
    k_R: float = p("N/m")
    m_R: float = p("kg", "nonnegative")
    b_R: float = p("N s/m", "nonnegative")


@dataclass(frozen=True)
class PrimarySuspension:
    k_vertical: float = p("N/m")
    k_longitudinal: float = p("N/m")
    k_lateral: float = p("N/m")
    b_vertical: float = p("N s/m", "nonnegative")
    b_longitudinal: float = p("N s/m", "nonnegative")
    b_lateral: float = p("N s/m", "nonnegative")


@dataclass(frozen=True)
class Steel:
    E: float = p("Pa")
    G: float = p("Pa")
    density: float = p("kg/m^3")


@dataclass(frozen=True)
class Gear:
    r_P: float = p("m")
    r_G: float = p("m")
    alpha: float = p("rad", "angle")
    beta: float = p("rad", "angle")
    gamma: float = p("rad", "angle")
    k_G: float = p("N/m")
    beta_G: float = p("s", "nonnegative")
    u_G: float = p("m")
    z_P: float = p("-", "nonnegative")  # teeth of the pinion (0: not given)
    z_G: float = p("-", "nonnegative")  # teeth of the gearbox wheel (0: not given)
    k_G_variation: float = p("-", "nonnegative")  # amplitude of k_G(theta) over one tooth pitch, in [0, 0.5)


@dataclass(frozen=True)
class Rotor:
    node_x: tuple[float, ...] = p("m", "list", length=16)
    element_outer_diameter: tuple[float, ...] = p("m", "list_positive", length=15)
    element_inner_diameter: tuple[float, ...] = p("m", "list_nonnegative", length=15)
    packet_body_mass: float = p("kg")
    packet_body_polar_inertia: float = p("kg m^2")
    packet_body_transverse_inertia: float = p("kg m^2")
    packet_k_axial: float = p("N/m")
    packet_k_shear: float = p("N/m")
    packet_k_torsion: float = p("N m/rad")
    packet_k_bending: float = p("N m/rad")
    ring_mass: float = p("kg")
    ring_polar_inertia: float = p("kg m^2")
    ring_transverse_inertia: float = p("kg m^2")
    ring_17_x: float = p("m", "any")
    ring_18_x: float = p("m", "any")
    bars_k_axial: float = p("N/m")
    bars_k_radial: float = p("N/m")
    bars_k_torsion: float = p("N m/rad")
    bars_k_bending: float = p("N m/rad")
    pinion_mass: float = p("kg")
    pinion_polar_inertia: float = p("kg m^2")
    pinion_transverse_inertia: float = p("kg m^2")
    beta_RM: float = p("s", "nonnegative")


@dataclass(frozen=True)
class RotorBearings:
    B1_k_axial: float = p("N/m")
    B1_k_eta: float = p("N/m")
    B1_k_zeta: float = p("N/m")
    B1_alpha: float = p("rad", "angle")
    B2_k_eta: float = p("N/m")
    B2_k_zeta: float = p("N/m")
    B2_alpha: float = p("rad", "angle")
    beta_B: float = p("s", "nonnegative")


@dataclass(frozen=True)
class GearboxWheel:
    I_G: float = p("kg m^2")


@dataclass(frozen=True)
class Stator:
    m_S: float = p("kg")
    I_xx: float = p("kg m^2")
    I_yy: float = p("kg m^2")
    I_zz: float = p("kg m^2")


@dataclass(frozen=True)
class Layout:
    rotor_axis_y: float = p("m", "any")
    rotor_axis_z: float = p("m", "any")
    rotor_x_origin: float = p("m", "any")
    point_19: Vec3 = p("m", "vec3")
    silent_block_A: Vec3 = p("m", "vec3")
    silent_block_B: Vec3 = p("m", "vec3")
    silent_block_C: Vec3 = p("m", "vec3")


@dataclass(frozen=True)
class SilentBlocks:
    A_k: Vec3 = p("N/m", "vec3_positive")
    B_k: Vec3 = p("N/m", "vec3_positive")
    C_k: Vec3 = p("N/m", "vec3_positive")
    loss_factor: float = p("-", "nonnegative")
    reference_frequency: float = p("Hz")


@dataclass(frozen=True)
class HollowShaft:
    node_x: tuple[float, ...] = p("m", "list", length=5)
    outer_diameter: float = p("m")
    inner_diameter: float = p("m", "nonnegative")
    disc_21_mass: float = p("kg")
    disc_21_polar_inertia: float = p("kg m^2")
    disc_21_transverse_inertia: float = p("kg m^2")
    disc_25_mass: float = p("kg")
    disc_25_polar_inertia: float = p("kg m^2")
    disc_25_transverse_inertia: float = p("kg m^2")
    beta_H: float = p("s", "nonnegative")


@dataclass(frozen=True)
class Clutch:
    k_torsion: float = p("N m/rad")
    k_radial: float = p("N/m")
    k_axial: float = p("N/m")
    k_tilting: float = p("N m/rad")
    beta: float = p("s", "nonnegative")


@dataclass(frozen=True)
class Wheelset:
    node_x: tuple[float, ...] = p("m", "list", length=7)
    axle_diameter: float = p("m")
    wheel_mass: float = p("kg")
    wheel_polar_inertia: float = p("kg m^2")
    wheel_transverse_inertia: float = p("kg m^2")
    journal_mass: float = p("kg", "nonnegative")
    beta_W: float = p("s", "nonnegative")


@dataclass(frozen=True)
class ShortCircuit:
    frequency: float = p("Hz")
    amplitude_ratio: float = p("-", "nonnegative")
    decay: float = p("1/s", "nonnegative")
    phase: str = field(metadata={"unit": "", "check": "choice_or_number",
                                 "choices": ("continuous",), "number_unit": "rad"})


@dataclass(frozen=True)
class DriveParameters:
    """The whole data set of one wheelset drive (docs/parameters.md)."""

    meta: Meta
    model: ModelOptions
    operating_point: OperatingPoint
    wheel_rail: WheelRail
    adhesion: Adhesion
    track: Track
    primary_suspension: PrimarySuspension
    steel: Steel
    gear: Gear
    rotor: Rotor
    rotor_bearings: RotorBearings
    gearbox_wheel: GearboxWheel
    stator: Stator
    layout: Layout
    silent_blocks: SilentBlocks
    hollow_shaft: HollowShaft
    disc_clutch: Clutch
    claw_clutch: Clutch
    wheelset: Wheelset
    short_circuit: ShortCircuit
