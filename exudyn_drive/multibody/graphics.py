"""The drive drawn in Exudyn, to scale from the data, with its deformations magnified.

`add_graphics(mbs, model, items)` adds one `ObjectGround`: its static graphics are the rails,
sleepers and the bogie frame outline; its ``graphicsDataUserFunction`` draws every moving part
from the visualization state (one read of the ODE2 coordinates, a vectorized transform of a mesh
built once). So the same drawing serves a live simulation, Exudyn's SolutionViewer and the
headless renderer of `render`, and costs nothing while Exudyn solves without a renderer.

Every vertex follows the pose of one paper node: p' = x_n + s u_n + A(s rot_n) (p - x_n), with s
the magnification ``scale``, u_n, rot_n the node's displacement and Tait-Bryan rotations (S
components, `NodeRigidBodyRxyz`) relative to the initial state (``relative_to="initial"``, the
static state the run starts from: the drawing shows the dynamic part) or to the undeformed
reference (``"reference"``). The two ends of a shaft section follow its two nodes, so bending and
torsion show. The gearbox wheel follows the stator with phi_19 on top (eq. 15). Nodes a reduced
body does not keep (Craig-Bampton interior nodes) are interpolated along the shaft. The drive
chain's rigid rolling is left out by default (``without_rolling``).

What is drawn and how big: `graphics_parts` (and docs/workbench_graphics.md).
"""
from __future__ import annotations

import numpy as np

from ..drive import dofs
from ..drive.model import DriveModel
from ..errors import DriveInputError
from .graphics_mesh import Mesh, rot_xyz
from .graphics_parts import COLOURS, GROUND_ROW, build_meshes  # noqa: F401 (COLOURS: part of this API)
from .items import DriveItems

RELATIVE_TO = ("initial", "reference")


class DriveGraphics:
    """The drawing of the drive in an ``mbs``: the `ObjectGround` ``ground`` that shows it.

    ``scale`` (the magnification) and ``relative_to`` may be changed between redraws.
    ``graphics_data(q)`` gives what the user function returns for ODE2 coordinates q.
    """

    def __init__(self, mbs, model: DriveModel, items: DriveItems, scale: float = 1.0,
                 relative_to: str = "initial", colours: dict | None = None, tiles: int = 24,
                 without_rolling: bool = True):
        check_scale(scale)
        if relative_to not in RELATIVE_TO:
            raise DriveInputError(f"relative_to = {relative_to!r}: expected one of {RELATIVE_TO}")
        if int(tiles) != tiles or tiles < 6:
            raise DriveInputError(f"tiles = {tiles!r}: expected an integer >= 6 (faces around a cylinder)")
        self.mbs, self.scale, self.relative_to = mbs, float(scale), relative_to
        self._exudyn_nodes = {int(k): int(v) for k, v in items.nodes.items() if isinstance(k, int)}
        if 20 not in self._exudyn_nodes:
            raise DriveInputError("items.nodes: has no stator node 20; expected the drive's DriveItems")
        pos = model.geometry.positions
        self.centres = np.zeros((33, 3))
        for n in range(1, 33):
            self.centres[n] = pos[n]
        self._interp = self._interpolation(model)
        self.without_rolling = bool(without_rolling)
        self._psi, self._w = self._rolling_mode(model)
        moving, translucent, static = build_meshes(model, colours, int(tiles))
        self._parts = [self._prepare(moving), self._prepare(translucent)]
        self.static_data = _triangle_list(static.points, static.normals, static.colors, static.triangles)
        self.n_triangles = moving.n_triangles + translucent.n_triangles + static.n_triangles
        self.radius = np.zeros(33)  # largest distance of a drawn point from its node, per row
        for m in (moving, translucent):
            r = np.linalg.norm(m.points - self.centres[m.anchors], axis=1)
            np.maximum.at(self.radius, m.anchors, r)
        self._index = None  # node -> ODE2 indices, after Assemble
        self._base = None
        self.ground = None

    def _interpolation(self, model: DriveModel) -> list[tuple[int, int, int, float]]:
        """(missing node, left, right, weight) for nodes a reduced body does not keep."""
        out = []
        for body in model.bodies:
            have = [n for n in body.nodes if n in self._exudyn_nodes]
            if len(have) < 2:
                raise DriveInputError(f"items.nodes: body {body.name} has {len(have)} of its nodes {body.nodes}; "
                                      "expected at least its two end nodes")
            x = {n: float(np.dot(self.centres[n], self.centres[body.nodes[-1]] - self.centres[body.nodes[0]]))
                 for n in body.nodes}
            for n in body.nodes:
                if n in have:
                    continue
                left = max((k for k in have if x[k] <= x[n]), key=lambda k: x[k], default=have[0])
                right = min((k for k in have if x[k] >= x[n]), key=lambda k: x[k], default=have[-1])
                w = 0.0 if right == left else (x[n] - x[left]) / (x[right] - x[left])
                out.append((n, left, right, w))
        return out

    @staticmethod
    def _rolling_mode(model: DriveModel) -> tuple[np.ndarray, np.ndarray]:
        """The rigid rolling mode psi (M-normalized) and M psi, as pose rows (33, 6) in S components."""
        psi = model.rigid_mode
        w = model.M @ psi
        out = np.zeros((2, 33, 6))
        for n in range(1, 33):
            s = dofs.node_start(n)
            if n == 19:
                out[:, 19, 3] = psi[s], w[s]
                continue
            A = model.geometry.frames[n]
            for k, v in enumerate((psi, w)):
                out[k, n, :3], out[k, n, 3:] = A @ v[s:s + 3], A @ v[s + 3:s + 6]
        return out[0], out[1]

    def _prepare(self, mesh: Mesh) -> dict:
        """Vertices sorted by anchor; offsets from the anchor's centre; fixed colours and triangles."""
        order = np.argsort(mesh.anchors, kind="stable")
        inverse = np.empty_like(order)
        inverse[order] = np.arange(order.size)
        anchors = mesh.anchors[order]
        rows = np.unique(anchors)
        bounds = np.searchsorted(anchors, rows), np.searchsorted(anchors, rows, side="right")
        return {"offsets": mesh.points[order] - self.centres[anchors], "normals": mesh.normals[order], "anchors": anchors,
                "colors": mesh.colors[order].ravel(), "triangles": inverse[mesh.triangles].ravel(),
                "slices": [(int(r), int(a), int(b)) for r, a, b in zip(rows, *bounds)]}

    # ---- state -> poses ----
    def _ode2_index(self) -> dict[int, np.ndarray]:
        if self._index is None:
            self._index = {n: self.mbs.GetNodeODE2Index(e) + np.arange(1 if n == 19 else 6)
                           for n, e in self._exudyn_nodes.items()}
        return self._index

    def base(self) -> np.ndarray:
        """The ODE2 coordinates the drawn displacements are measured from."""
        if self._base is None:
            import exudyn as exu

            n = self.mbs.systemData.ODE2Size()
            self._base = (np.asarray(self.mbs.systemData.GetODE2Coordinates(
                configuration=exu.ConfigurationType.Initial)) if self.relative_to == "initial" else np.zeros(n))
        return self._base

    def displacements(self, q: np.ndarray) -> np.ndarray:
        """(33, 6) unmagnified displacement and rotation of every pose row for ODE2 coordinates q."""
        dq = np.asarray(q, dtype=float) - self.base()
        d = np.zeros((33, 6))
        for n, idx in self._ode2_index().items():
            if n == 19:
                d[19, 3] = dq[idx[0]]
            else:
                d[n] = dq[idx]
        for n, a, b, w in self._interp:
            d[n] = (1.0 - w) * d[a] + w * d[b]
        if self.without_rolling:  # take out the drive chain's rigid rolling: psi (psi^T M q)
            d -= np.sum(self._w * d) * self._psi
        return d

    def poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Magnified translations (33, 3) and rotation matrices (33, 3, 3) of the pose rows."""
        d = self.scale * self.displacements(q)
        d[19, 3:] += d[20, 3:]  # eq. (15): the gearbox wheel turns with the stator, phi_19 on top
        R = rot_xyz(d[:, 3:])
        t = d[:, :3].copy()
        t[19] = t[20] + (R[20] - np.eye(3)) @ (self.centres[19] - self.centres[20])
        t[GROUND_ROW], R[GROUND_ROW] = 0.0, np.eye(3)
        return t, R

    def graphics_data(self, q: np.ndarray) -> list[dict]:
        """The moving parts as TriangleLists (opaque, translucent) for ODE2 coordinates q."""
        t, R = self.poses(q)
        out = []
        for part in self._parts:
            X = np.empty_like(part["offsets"])
            N = np.empty_like(part["normals"])
            for row, a, b in part["slices"]:
                X[a:b] = part["offsets"][a:b] @ R[row].T + (self.centres[row] + t[row])
                N[a:b] = part["normals"][a:b] @ R[row].T
            out.append({"type": "TriangleList", "points": X.ravel(), "normals": N.ravel(), "colors": part["colors"],
                        "triangles": part["triangles"]})
        return out

    def vertex_anchors(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose row (paper node, 0 = fixed) of every point of the two TriangleLists `graphics_data` returns."""
        return self._parts[0]["anchors"], self._parts[1]["anchors"]

    def caption(self) -> str:
        """What the drawing shows, for a frame's caption."""
        what = "from the initial state" if self.relative_to == "initial" else "from the undeformed geometry"
        rolling = ", rigid rolling left out" if self.without_rolling else ""
        return f"displacements x {self.scale:g} {what}{rolling}"

    def draw(self, mbs, itemNumber) -> list[dict]:
        """The ``graphicsDataUserFunction``: the drive at the visualization state."""
        import exudyn as exu

        return self.graphics_data(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Visualization))

    def motion_measure(self, q: np.ndarray) -> float:
        """Largest unmagnified motion of a drawn point, |u_n| + |rot_n| r_n over the nodes [m]."""
        d = self.displacements(q)
        d[19, 3:] += d[20, 3:]
        return float(np.max(np.linalg.norm(d[:, :3], axis=1) + np.linalg.norm(d[:, 3:], axis=1) * self.radius))

    def suggest_scale(self, states, drawn: float = 0.05) -> float:
        """The scale that draws the largest motion over ``states`` ((t, q) pairs or q) as ``drawn`` metres."""
        peak = max((self.motion_measure(s[1] if isinstance(s, tuple) else s) for s in states), default=0.0)
        return float(drawn / peak) if peak > 0 else 1.0


def check_scale(scale) -> float:
    try:
        s = float(scale)
    except (TypeError, ValueError):
        s = float("nan")
    if not (np.isfinite(s) and s >= 0):
        raise DriveInputError(f"scale = {scale!r}: expected a magnification >= 0 (1 = true size, 0 = undeformed)")
    return s


def _triangle_list(points, normals, colors, triangles) -> dict:
    return {"type": "TriangleList", "points": np.ascontiguousarray(points).ravel(),
            "normals": np.ascontiguousarray(normals).ravel(), "colors": np.ascontiguousarray(colors).ravel(),
            "triangles": np.ascontiguousarray(triangles).ravel()}


def add_graphics(mbs, model: DriveModel, items: DriveItems, scale: float = 1.0, relative_to: str = "initial",
                 colours: dict | None = None, tiles: int = 24, without_rolling: bool = True) -> DriveGraphics:
    """Add the drive's graphics to ``mbs`` (one `ObjectGround`; call before ``mbs.Assemble()``).

    scale: magnification of the displacements and rotations (1 = true size); relative_to:
    ``"initial"`` (from the state the run starts in: the dynamic part) or ``"reference"`` (from
    the undeformed geometry); colours: component -> RGBA, overriding `COLOURS`; tiles: faces
    around a cylinder; without_rolling: leave out the drive chain's rigid rolling (the one rigid-body
    mode of eq. 37: the drive rolls, it does not deform). Returns the `DriveGraphics` (its
    ``ground`` is the new object).
    """
    import exudyn.itemInterface as eii

    ffrf = getattr(items, "ffrf_drive", None)
    if ffrf is not None:  # the finite-rotation drive draws itself turning (multibody/ffrf/graphics.py)
        return ffrf.add_graphics(scale, relative_to, colours, tiles)
    g = DriveGraphics(mbs, model, items, scale, relative_to, colours, tiles, without_rolling)
    g.ground = int(mbs.AddObject(eii.ObjectGround(
        name="drive_graphics", referencePosition=[0.0, 0.0, 0.0],
        visualization=eii.VObjectGround(graphicsData=[g.static_data], graphicsDataUserFunction=g.draw))))
    return g
