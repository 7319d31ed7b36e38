"""Triangle meshes for the drive's graphics: solids of revolution, gear discs, boxes, prisms (numpy).

A `Mesh` is geometry in the stator frame S at the reference configuration. Every vertex has an
anchor: the row of the pose table (see `graphics`) whose motion it follows, so that a shaft
section whose two ends follow its two nodes bends and twists with them. Every vertex carries its
own normal and colour (faces do not share vertices: sharp edges, flat or smooth as built).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """Points (n, 3) in S, normals (n, 3), triangles (m, 3) indices, colours (n, 4) RGBA, anchors (n,)."""

    points: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    colors: np.ndarray
    anchors: np.ndarray

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_triangles(self) -> int:
        return int(self.triangles.shape[0])


def merge(meshes: list[Mesh]) -> Mesh:
    """One mesh of many (triangle indices shifted)."""
    offsets = np.cumsum([0] + [m.n_points for m in meshes])
    return Mesh(points=np.concatenate([m.points for m in meshes]).reshape(-1, 3),
                normals=np.concatenate([m.normals for m in meshes]).reshape(-1, 3),
                triangles=np.concatenate([m.triangles + o for m, o in zip(meshes, offsets)]).reshape(-1, 3),
                colors=np.concatenate([m.colors for m in meshes]).reshape(-1, 4),
                anchors=np.concatenate([m.anchors for m in meshes]).astype(int))


def basis(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Right-handed orthonormal (a, e1, e2) with a along ``axis`` (e1 x e2 = a)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    helper = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(helper, a)
    e1 /= np.linalg.norm(e1)
    return a, e1, np.cross(a, e1)


def _quads(corners: np.ndarray, normals: np.ndarray, colors: np.ndarray, anchors: np.ndarray) -> Mesh:
    """Quads (q, 4, 3) with one normal, colour and the anchors of their 4 corners -> a Mesh.

    The triangle winding is made counter-clockwise about the given normal.
    """
    q = corners.shape[0]
    pts = corners.reshape(-1, 3)
    nrm = np.repeat(normals, 4, axis=0) if normals.ndim == 2 and normals.shape[0] == q else normals.reshape(-1, 3)
    base = 4 * np.arange(q)[:, None]
    tri = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])
    cr = np.cross(pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]])
    flip = np.einsum("ij,ij->i", cr, nrm[tri[:, 0]]) < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    col = np.repeat(colors, 4, axis=0) if colors.shape[0] == q else colors.reshape(-1, 4)
    return Mesh(pts, nrm, tri, col, np.asarray(anchors).reshape(-1).astype(int))


def revolve(contour, anchors, p0, axis, color, tiles: int = 24, stripes: int = 0) -> Mesh:
    """Solid of revolution of a closed polyline ``contour`` [(axial, radius), ...] about ``axis`` at p0.

    Order the contour counter-clockwise in the (axial, radius) plane, e.g. a hollow section
    [(0, r_i), (0, r_o), (L, r_o), (L, r_i), (0, r_i)]. ``anchors``: one pose row per contour point.
    stripes: that many darker bands around the circumference (they show a magnified torsion).
    Normals: radial-smooth around, flat along the contour.
    """
    c = np.asarray(contour, dtype=float)
    anc = np.asarray(anchors, dtype=int)
    a, e1, e2 = basis(axis)
    p0 = np.asarray(p0, dtype=float)
    th = np.linspace(0.0, 2 * np.pi, tiles + 1)
    er = np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2  # (tiles + 1, 3)
    seg = np.diff(c, axis=0)  # (s, 2)
    length = np.hypot(seg[:, 0], seg[:, 1])
    keep = length > 0
    n_ax, n_rad = -seg[:, 1] / np.where(keep, length, 1.0), seg[:, 0] / np.where(keep, length, 1.0)
    shade = np.ones(tiles)
    if stripes:
        shade[(np.arange(tiles) * 2 * stripes // tiles) % 2 == 1] = 0.78
    col = np.asarray(color, dtype=float)
    segs = np.nonzero(keep)[0]
    k_idx = np.stack([segs, segs + 1, segs + 1, segs], -1)[:, None, :]  # (s, 1, 4): contour point per corner
    t_idx = np.stack([np.arange(tiles), np.arange(tiles), np.arange(1, tiles + 1), np.arange(1, tiles + 1)], -1)
    t_idx = t_idx[None, :, :]  # (1, tiles, 4)
    corners = p0 + c[k_idx, 0][..., None] * a + c[k_idx, 1][..., None] * er[t_idx]  # (s, tiles, 4, 3)
    normals = n_ax[segs][:, None, None, None] * a + n_rad[segs][:, None, None, None] * er[t_idx]
    colors = np.concatenate([np.multiply.outer(shade, col[:3]), np.tile(col[3:], (tiles, 1))], 1)
    colors = np.broadcast_to(colors, (segs.size, tiles, 4))
    anch = np.broadcast_to(anc[k_idx], (segs.size, tiles, 4))
    return _quads(corners.reshape(-1, 4, 3), normals.reshape(-1, 4, 3), colors.reshape(-1, 4), anch.reshape(-1, 4))


def tube(p0, axis, length, r_outer, r_inner, anchor0, anchor1, color, tiles: int = 24, stripes: int = 0) -> Mesh:
    """A (hollow if r_inner > 0) cylinder from p0 along the unit ``axis``; its ends follow two anchors."""
    ri = max(float(r_inner), 0.0)
    contour = [(0, ri), (0, r_outer), (length, r_outer), (length, ri), (0, ri)]
    return revolve(contour, [anchor0, anchor0, anchor1, anchor1, anchor0], p0, axis, color, tiles, stripes)


def gear(center, axis, toward, r_pitch: float, teeth: int, width: float, r_bore: float, color, anchor: int,
         helix: float = 0.0, gap_toward: bool = False) -> Mesh:
    """A spur/helical gear disc: trapezoidal teeth of module 2 r_pitch / teeth on the pitch radius.

    ``toward``: direction (perpendicular to the axis) of the mating gear; a tooth (or, with
    gap_toward, a gap) points there, so a pinion and a wheel mesh. helix: helix angle [rad]
    (the back face turned by width tan(helix) / r_pitch).
    """
    a = np.asarray(axis, dtype=float)
    a /= np.linalg.norm(a)
    e1 = np.asarray(toward, dtype=float) - np.dot(toward, a) * a
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    m = 2.0 * r_pitch / teeth
    r_tip, r_root = r_pitch + m, max(r_pitch - 1.25 * m, r_bore + 0.2 * m)
    pitch = 2 * np.pi / teeth
    off = 0.5 * pitch if gap_toward else 0.0
    k = np.arange(teeth)[:, None] * pitch + off
    ang = (k + pitch * np.array([-0.30, -0.16, 0.16, 0.30])).ravel()
    rad = np.tile([r_root, r_tip, r_tip, r_root], teeth)
    twist = width * np.tan(helix) / r_pitch
    center = np.asarray(center, dtype=float)

    def pt(angle, radius, x):  # x in [-w/2, w/2]
        ang_x = angle + twist * (x / width + 0.5) if width else angle
        radius = np.broadcast_to(radius, np.shape(ang_x))[..., None]
        return center + x * a + radius * (np.cos(ang_x)[..., None] * e1 + np.sin(ang_x)[..., None] * e2)

    nxt = np.roll(np.arange(ang.size), -1)
    h = 0.5 * width
    quads, nrms = [], []
    for x, sign in ((-h, -1.0), (h, 1.0)):  # faces: annular strips between the bore and the profile
        q = np.stack([pt(ang, r_bore, x), pt(ang, rad, x), pt(ang[nxt], rad[nxt], x), pt(ang[nxt], r_bore, x)], 1)
        quads.append(q)
        nrms.append(np.tile(sign * a, (q.shape[0], 1)))
    for radius, outward in ((rad, 1.0), (np.full(ang.shape, r_bore), -1.0)):  # profile walls, bore wall
        r1 = radius[nxt]
        q = np.stack([pt(ang, radius, -h), pt(ang[nxt], r1, -h), pt(ang[nxt], r1, h), pt(ang, radius, h)], 1)
        n = np.cross(q[:, 1] - q[:, 0], q[:, 3] - q[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
        mid = q.mean(axis=1) - center
        n *= np.where(np.einsum("ij,ij->i", n, mid) * outward < 0, -1.0, 1.0)[:, None]
        quads.append(q)
        nrms.append(n)
    corners = np.concatenate(quads)
    return _quads(corners, np.concatenate(nrms), np.tile(np.asarray(color, float), (corners.shape[0], 1)),
                  np.full((corners.shape[0], 4), anchor))


def prism(polygon, origin, e1, e2, axis, width: float, color, anchor) -> Mesh:
    """A straight prism: the convex polygon [(s, t), ...] in the plane (origin, e1, e2), extruded by
    ``width`` along ``axis`` (centred). ``anchor``: one pose row, or one per corner of the polygon
    (the same anchors on both faces)."""
    poly = np.asarray(polygon, dtype=float)
    o, e1, e2, a = (np.asarray(v, dtype=float) for v in (origin, e1, e2, axis))
    anc = np.broadcast_to(np.asarray(anchor, dtype=int), (poly.shape[0],))
    p = o + poly[:, :1] * e1 + poly[:, 1:] * e2
    cen, c_anchor = p.mean(axis=0), int(anc[0])
    nxt = np.roll(np.arange(len(p)), -1)
    quads, nrms, anch = [], [], []
    for sign in (-1.0, 1.0):  # faces: fans from the centre as degenerate quads
        off = sign * 0.5 * width * a
        for i, j in zip(range(len(p)), nxt):
            quads.append([cen + off, p[i] + off, p[j] + off, cen + off])
            nrms.append(sign * a)
            anch.append([c_anchor, anc[i], anc[j], c_anchor])
    for i, j in zip(range(len(p)), nxt):
        lo, hi = -0.5 * width * a, 0.5 * width * a
        quads.append([p[i] + lo, p[j] + lo, p[j] + hi, p[i] + hi])
        n = np.cross(p[j] - p[i], a)
        n /= np.linalg.norm(n)
        nrms.append(n if np.dot(n, 0.5 * (p[i] + p[j]) - cen) > 0 else -n)
        anch.append([anc[i], anc[j], anc[j], anc[i]])
    q = np.array(quads)
    return _quads(q, np.array(nrms), np.tile(np.asarray(color, float), (q.shape[0], 1)), np.array(anch))


def box(center, size, color, anchor, split_axis: int | None = None, anchor_high: int | None = None) -> Mesh:
    """An axis-aligned box; with split_axis, its corners on the + side of that axis follow anchor_high."""
    c, s = np.asarray(center, dtype=float), 0.5 * np.asarray(size, dtype=float)
    poly = np.array([[-s[0], -s[1]], [s[0], -s[1]], [s[0], s[1]], [-s[0], s[1]]])
    if split_axis is None or anchor_high is None:
        return prism(poly, c, [1, 0, 0], [0, 1, 0], [0, 0, 1], 2 * s[2], color, anchor)
    # split along an axis: build the prism with that axis in the polygon plane
    axes = np.eye(3)
    other = [i for i in range(3) if i != split_axis]
    poly = np.array([[-s[split_axis], -s[other[0]]], [s[split_axis], -s[other[0]]],
                     [s[split_axis], s[other[0]]], [-s[split_axis], s[other[0]]]])
    anc = [anchor, anchor_high, anchor_high, anchor]
    e1, e2 = axes[split_axis], axes[other[0]]
    return prism(poly, c, e1, e2, np.cross(e1, e2), 2 * s[other[1]], color, anc)


def rot_xyz(angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (k, 3, 3) of Tait-Bryan angles (k, 3), A = A_x A_y A_z (NodeRigidBodyRxyz)."""
    c, s = np.cos(angles), np.sin(angles)
    c0, c1, c2 = c[:, 0], c[:, 1], c[:, 2]
    s0, s1, s2 = s[:, 0], s[:, 1], s[:, 2]
    return np.stack([np.stack([c1 * c2, -c1 * s2, s1], -1),
                     np.stack([s0 * s1 * c2 + c0 * s2, -s0 * s1 * s2 + c0 * c2, -s0 * c1], -1),
                     np.stack([-c0 * s1 * c2 + s0 * s2, c0 * s1 * s2 + s0 * c2, c0 * c1], -1)], 1)
