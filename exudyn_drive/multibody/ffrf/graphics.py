"""The finite-rotation drive drawn turning: the meshes of `graphics_parts`, posed from the FFRF state.

Every pose row (paper node) gets its actual rotation about its own axis (the spin: the gears' teeth
and the shafts' stripes turn), while its translation and tilt are magnified by ``scale`` and
measured from the state the run starts in (``relative_to="initial"``, the dynamic part) or from the
undeformed geometry (``"reference"``). The stator turns by its (magnified) rotation. The parts fixed
to a spinning node (bearing rings, axle boxes) turn with it.
"""
from __future__ import annotations

import numpy as np

from ...errors import DriveInputError
from ..graphics import RELATIVE_TO, DriveGraphics, _triangle_list, check_scale
from ..graphics_parts import GROUND_ROW, build_meshes
from .kinematics import compose, expmap_array, rotation_vector_array, swing_twist_array
from .paper_map import _frame, section_states

STATOR = 20


class FFRFDriveGraphics(DriveGraphics):
    """`DriveGraphics` for an `FFRFDrive`: poses from the frames and modal coordinates, spin included."""

    def __init__(self, drive, scale: float = 1.0, relative_to: str = "initial", colours: dict | None = None,
                 tiles: int = 24):
        check_scale(scale)
        if relative_to not in RELATIVE_TO:
            raise DriveInputError(f"relative_to = {relative_to!r}: expected one of {RELATIVE_TO}")
        model = drive.model
        self.drive, self.mbs, self.scale, self.relative_to = drive, drive.mbs, float(scale), relative_to
        self.without_rolling = False
        self.centres = np.zeros((33, 3))
        for n in range(1, 33):
            self.centres[n] = model.geometry.positions[n]
        moving, translucent, static = build_meshes(model, colours, int(tiles))
        self._parts = [self._prepare(moving), self._prepare(translucent)]
        self.static_data = _triangle_list(static.points, static.normals, static.colors, static.triangles)
        self.n_triangles = moving.n_triangles + translucent.n_triangles + static.n_triangles
        self.radius = np.zeros(33)
        for m in (moving, translucent):
            r = np.linalg.norm(m.points - self.centres[m.anchors], axis=1)
            np.maximum.at(self.radius, m.anchors, r)
        self._base_pose = None
        self.ground = None

    # ---- state -> actual poses ----
    def _states(self, q: np.ndarray) -> dict:
        sd = self.mbs.systemData
        out = {}
        for n in self.drive.state_nodes:
            idx = np.asarray(sd.GetNodeLTGODE2(n), dtype=int)
            out[n] = (np.asarray(q, dtype=float)[idx][None, :], np.zeros((1, idx.size)))
        return out

    def actual(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x (33, 3), twist (33,), tilt (33, 2), frame N (33, 3, 3)) of every row; the stator's rotation vector
        in tilt/twist slots is kept separately (row 20: twist 0, ``self._stator_rot``)."""
        d, geom = self.drive, self.drive.model.geometry
        states = self._states(q)
        mbs = self.mbs
        ref = lambda n: np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), dtype=float)  # noqa: E731
        x, twist, tilt, N = np.zeros((33, 3)), np.zeros(33), np.zeros((33, 2)), np.tile(np.eye(3), (33, 1, 1))
        for fb in d.bodies.values():
            for node, (xn, R, _, _) in zip(fb.body.nodes, section_states(
                    fb, *states[fb.frame_node], *states[fb.modal_node], ref(fb.frame_node))):
                x[node], N[node] = xn[0], fb.A0
                phi, tau = swing_twist_array(np.einsum("ji,tjk->tik", fb.A0, R))
                twist[node], tilt[node] = phi[0], tau[0]
        for node in (17, 18, 19, STATOR):
            n = d.items.nodes[node]
            xn, R, _, _ = _frame(*states[n], ref(n))
            N[node] = geom.frames[node] if node != 19 else np.eye(3)
            x[node] = xn[0]
            if node == STATOR:
                self._stator_rot = rotation_vector_array(R)[0]
                continue
            phi, tau = swing_twist_array(np.einsum("ji,tjk->tik", N[node], R))
            twist[node], tilt[node] = phi[0], tau[0]
        return x, twist, tilt, N

    def poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Magnified translations (33, 3) and rotation matrices (33, 3, 3) of the pose rows, spin unmagnified."""
        x, twist, tilt, N = self.actual(q)
        rot_S = self._stator_rot.copy()
        if self.relative_to == "initial":
            if self._base_pose is None:
                import exudyn as exu

                q0 = np.asarray(self.mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
                x0, _, tilt0, _ = self.actual(q0)
                self._base_pose = (x0, tilt0, self._stator_rot.copy())
                self._stator_rot = rot_S
            x0, tilt0, rot0 = self._base_pose
        else:
            x0, tilt0, rot0 = self.centres, np.zeros((33, 2)), np.zeros(3)
        s = self.scale
        t = s * (x - x0)
        R = np.tile(np.eye(3), (33, 1, 1))
        RS = expmap_array((s * (rot_S - rot0))[None])[0]
        for n in range(1, 33):
            if n == STATOR:
                R[n] = RS
                continue
            tl = tilt0[n] + s * (tilt[n] - tilt0[n])
            E = compose(tl[0], tl[1], twist[n])
            R[n] = N[n] @ E @ N[n].T
            if n == 19:  # the wheel turns in the stator
                R[n] = RS @ R[n]
        t[19] = t[STATOR] + (RS - np.eye(3)) @ (self.centres[19] - self.centres[STATOR])
        t[GROUND_ROW], R[GROUND_ROW] = 0.0, np.eye(3)
        return t, R

    def displacements(self, q: np.ndarray) -> np.ndarray:
        """(33, 6): magnified-free translation from the base and the tilt/rotation deviation (for scales)."""
        x, twist, tilt, N = self.actual(q)
        d = np.zeros((33, 6))
        d[:, :3] = x - self.centres
        d[:, 4:6] = tilt
        d[STATOR, 3:6] = self._stator_rot
        return d

    def caption(self) -> str:
        what = "from the initial state" if self.relative_to == "initial" else "from the undeformed geometry"
        return f"finite rotations: spin true size, deflections x {self.scale:g} {what}"


def add_ffrf_graphics(drive, scale: float = 1.0, relative_to: str = "initial", colours: dict | None = None,
                      tiles: int = 24) -> FFRFDriveGraphics:
    """Add the turning drive's graphics (one `ObjectGround`; Assemble() afterwards)."""
    import exudyn.itemInterface as eii

    g = FFRFDriveGraphics(drive, scale, relative_to, colours, tiles)
    g.ground = int(drive.mbs.AddObject(eii.ObjectGround(
        name="drive_graphics", referencePosition=[0.0, 0.0, 0.0],
        visualization=eii.VObjectGround(graphicsData=[g.static_data], graphicsDataUserFunction=g.draw))))
    return g
