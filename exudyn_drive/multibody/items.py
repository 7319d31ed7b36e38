"""What the drive put into an Exudyn system, by the paper's names (the return value of `add_drive`)."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class DriveItems:
    """Exudyn item numbers of the drive in the caller's ``mbs``, keyed by the paper's names.

    nodes: paper node number (1-32; interior nodes of reduced bodies are absent) or the name of an
    auxiliary node (``"mesh_deformation"``, ``"rotor_modes"``, ...) -> node number.
    objects: ``"rotor"``, ``"stator"``, ``"ring_17"``, coupling names (``"bearing_B2"``,
    ``"silent_block_B"``, ``"disc_clutch"``, ...), ``"gear_mesh"``, ``"creep_28"``, ... -> object number.
    markers, loads, sensors: name -> number. types: item name -> Exudyn type name
    (``"ObjectGenericODE2"``, ``"ObjectConnectorCartesianSpringDamper"``, ``"LoadCoordinate"``, ...).
    """

    nodes: dict[int | str, int] = field(default_factory=dict)
    objects: dict[str, int] = field(default_factory=dict)
    markers: dict[str, int] = field(default_factory=dict)
    loads: dict[str, int] = field(default_factory=dict)
    sensors: dict[str, int] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    ground: int | None = None

    def node(self, key: int | str) -> int:
        """The Exudyn node of paper node ``key`` (or of an auxiliary node by name)."""
        try:
            return self.nodes[key]
        except KeyError:
            raise KeyError(f"node {key!r}: not in this model; it has {sorted(self.nodes, key=str)}") from None

    def object(self, name: str) -> int:
        """The Exudyn object of drive component ``name`` (``"bearing_B2"``, ``"rotor"``, ``"gear_mesh"``)."""
        try:
            return self.objects[name]
        except KeyError:
            raise KeyError(f"object {name!r}: not in this model; it has {sorted(self.objects)}") from None


class ItemRecorder:
    """For a builder with ``self.mbs`` and ``self.items`` (`DriveItems`): add an item and record it by name."""

    mbs: object
    items: DriveItems

    def add_object(self, name: str, obj) -> int:
        idx = int(self.mbs.AddObject(obj))
        self.items.objects[name] = idx
        self.items.types[name] = type(obj).__name__
        return idx

    def add_marker(self, name: str, marker) -> int:
        idx = int(self.mbs.AddMarker(marker))
        self.items.markers[name] = idx
        return idx

