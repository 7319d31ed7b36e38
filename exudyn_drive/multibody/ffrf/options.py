"""Choices of the finite-rotation (FFRF) build: component modes per body, solver defaults."""
from __future__ import annotations

from dataclasses import dataclass, field

from ...errors import DriveInputError

BODIES = ("rotor", "hollow_shaft", "wheelset")
# component modes per body: the static modes of its coupling coordinates (rotor 20, hollow shaft 6,
# wheelset 13) plus normal modes up to about 3 kHz (docs/ffrf.md: accuracy and cost per mode count)
MODES_DEFAULT = {"rotor": 28, "hollow_shaft": 12, "wheelset": 21}
SPECTRAL_RADIUS = 0.9  # 1.0 (no numerical damping) is unstable on spinning FFRF bodies


@dataclass(frozen=True)
class FFRFOptions:
    """modes: body name -> number of component modes (an int sets every body)."""

    modes: dict = field(default_factory=lambda: dict(MODES_DEFAULT))
    load_jacobians: bool = True  # Jacobian-only elements for the mesh and creep loads (Newton's convergence)

    @classmethod
    def from_value(cls, value, load_jacobians: bool = True) -> "FFRFOptions":
        """From BuildOptions.ffrf_modes: None (defaults), an int (every body) or a dict (some bodies)."""
        if value is None:
            return cls(load_jacobians=load_jacobians)
        if isinstance(value, bool) or not isinstance(value, (int, dict)):
            raise DriveInputError(f"ffrf_modes = {value!r}: expected an int or a dict body -> int with bodies {BODIES}")
        modes = dict(MODES_DEFAULT)
        if isinstance(value, int):
            return cls({b: value for b in BODIES}, load_jacobians)
        for key, n in value.items():
            if key not in BODIES:
                raise DriveInputError(f"ffrf_modes[{key!r}]: expected a body of {BODIES}")
            if isinstance(n, bool) or not isinstance(n, int):
                raise DriveInputError(f"ffrf_modes[{key!r}] = {n!r}: expected a number of component modes (int)")
            modes[key] = n
        return cls(modes, load_jacobians)

    def modes_of(self, body: str) -> int:
        return int(self.modes[body])
