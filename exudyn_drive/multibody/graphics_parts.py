"""What the drive's graphics draw, and how big: meshes of every part in S, sized from the data.

Sizes (docs/workbench_graphics.md): shaft sections as tubes of their diameters; packet bodies,
rings, clutch discs and wheels as discs whose radii and widths reproduce their mass and polar
inertia at the steel density around their shaft (the wheel at the rolling radius r); pinion and
gearbox wheel as gear discs of the pitch radii r_P, r_G (module 10 mm nominal, helix angle beta,
face width from the pinion's mass); the stator as the box of its principal inertia about node
20, with the gearbox housing around the gear pair, translucent; silent blocks, bearings, axle
boxes, primary springs, rails and the frame outline as symbols of nominal size at the data's
points. Each vertex is anchored to the pose row of the node it follows (row n = paper node n,
row 19 = the gearbox wheel, row 0 = fixed).
"""
from __future__ import annotations

import numpy as np

from ..drive import dofs
from ..drive.model import DriveModel
from .graphics_mesh import Mesh, box, gear, merge, prism, tube

COLOURS: dict[str, tuple[float, float, float, float]] = {
    "rotor_shaft": (0.30, 0.45, 0.85, 1.0), "packet": (0.58, 0.30, 0.75, 1.0), "rings": (0.92, 0.50, 0.12, 1.0),
    "gears": (0.95, 0.82, 0.10, 1.0), "stator": (0.20, 0.70, 0.30, 0.22), "stator_edges": (0.10, 0.45, 0.18, 1.0),
    "silent_blocks": (0.12, 0.12, 0.12, 1.0), "hollow_shaft": (0.10, 0.75, 0.80, 1.0),
    "clutches": (0.92, 0.25, 0.62, 1.0), "axle": (0.62, 0.62, 0.64, 1.0), "wheels": (0.82, 0.12, 0.12, 1.0),
    "bearings": (0.25, 0.25, 0.30, 1.0), "axle_boxes": (0.30, 0.30, 0.35, 1.0), "springs": (0.15, 0.15, 0.15, 1.0),
    "rails": (0.42, 0.30, 0.22, 1.0), "sleepers": (0.70, 0.66, 0.60, 1.0), "bogie_frame": (0.50, 0.50, 0.52, 1.0),
}
GROUND_ROW = 0  # pose-table row of the fixed parts; row n is paper node n (19: the gearbox wheel)


NOMINAL_MODULE = 0.010  # [m] drawn when the data give no tooth numbers (z_P = z_G = 0)


def tooth_numbers(g) -> tuple[int, int]:
    """(z_P, z_G) to draw: the data's, or from a nominal module when the data give none."""
    if g.z_P > 0 and g.z_G > 0:
        return int(g.z_P), int(g.z_G)
    z_p = max(8, int(round(2 * g.r_P / NOMINAL_MODULE)))
    return z_p, max(8, int(round(g.r_G / g.r_P * z_p)))


def disc_size(mass: float, polar_inertia: float, r_inner: float, density: float) -> tuple[float, float]:
    """(r_outer, width) of a steel disc on a bore r_inner with this mass and polar inertia.

    J = m (r_o^2 + r_i^2) / 2 and m = rho pi (r_o^2 - r_i^2) w; a bore too large for J is dropped.
    """
    ro2 = 2.0 * polar_inertia / mass - r_inner ** 2
    if ro2 <= 1.01 * r_inner ** 2:
        r_inner, ro2 = 0.0, 2.0 * polar_inertia / mass
    return float(np.sqrt(ro2)), float(mass / (density * np.pi * (ro2 - r_inner ** 2)))


def stator_box(m: float, inertia: tuple[float, float, float]) -> np.ndarray:
    """Edges (a, b, c) along x, y, z of the homogeneous box with the stator's principal inertia."""
    Ixx, Iyy, Izz = inertia
    sq = 6.0 / m * np.array([Iyy + Izz - Ixx, Ixx + Izz - Iyy, Ixx + Iyy - Izz])
    return np.sqrt(np.clip(sq, 1e-4, None))


def _section_radii(sections, k: int) -> float:
    """Outer radius of the shaft at its node k: the larger of the adjacent sections."""
    near = [sections[i].outer_diameter for i in (k - 1, k) if 0 <= i < len(sections)]
    return 0.5 * max(near)


def build_meshes(model: DriveModel, colours: dict, tiles: int = 24) -> tuple[Mesh, Mesh, Mesh]:
    """(moving opaque, moving translucent, static) meshes of the drive in S; anchors = pose rows."""
    p, pos = model.params, model.geometry.positions
    rho = p.steel.density
    col = {**COLOURS, **(colours or {})}
    rotor, hollow, wheelset = (next(b for b in model.bodies if b.name == n) for n in ("rotor", "hollow_shaft",
                                                                                       "wheelset"))
    moving: list[Mesh] = []

    def shaft(body, colour, stripes=4):
        secs = body.shaft.sections
        for e, (a, b) in enumerate(zip(body.nodes[:-1], body.nodes[1:])):
            v = pos[b] - pos[a]
            L = float(np.linalg.norm(v))
            s = secs[e]
            moving.append(tube(pos[a], v / L, L, 0.5 * s.outer_diameter, 0.5 * s.inner_diameter, a, b, colour,
                               tiles, stripes))

    shaft(rotor, col["rotor_shaft"])
    ax_r = (pos[16] - pos[1]) / np.linalg.norm(pos[16] - pos[1])  # rotor axis, from node 1 towards the pinion
    r_sec = rotor.shaft.sections
    idx_r = {n: k for k, n in enumerate(rotor.nodes)}
    r_packet = 0.0
    for d in rotor.shaft.discs[:-1]:  # packet bodies (the last disc is the pinion)
        node = rotor.nodes[d.node]
        ri = _section_radii(r_sec, d.node)
        ro, w = disc_size(d.mass, d.polar_inertia, ri, rho)
        r_packet = max(r_packet, ro)
        moving.append(tube(pos[node] - 0.5 * w * ax_r, ax_r, w, ro, ri, node, node, col["packet"], tiles, 6))
    r = p.rotor
    for ring in (17, 18):  # short-circuit rings at the packet's outer radius: the inner radius from J
        ri2 = 2.0 * r.ring_polar_inertia / r.ring_mass - r_packet ** 2
        if 0.0 < ri2 < r_packet ** 2:
            ro, ri = r_packet, float(np.sqrt(ri2))
        else:
            ro, ri = disc_size(r.ring_mass, r.ring_polar_inertia, 0.0, rho)[0], 0.0
        w = r.ring_mass / (rho * np.pi * (ro ** 2 - ri ** 2))
        moving.append(tube(pos[ring] - 0.5 * w * ax_r, ax_r, w, ro, ri, ring, ring, col["rings"], tiles, 6))
    for node in (3, 14):  # bearings B1, B2
        ri = _section_radii(r_sec, idx_r[node])
        moving.append(tube(pos[node] - 0.02 * ax_r, ax_r, 0.04, ri + 0.035, ri, node, node, col["bearings"], tiles))

    # gear pair: pitch radii r_P, r_G; face width from the pinion's mass
    g = p.gear
    r_bore_p = _section_radii(r_sec, len(rotor.nodes) - 1)
    width = r.pinion_mass / (rho * np.pi * (g.r_P ** 2 - r_bore_p ** 2))
    z_p, z_g = tooth_numbers(g)
    to_wheel = pos[19] - pos[16]
    moving.append(gear(pos[16], ax_r, to_wheel, g.r_P, z_p, width, r_bore_p, col["gears"], 16, helix=g.beta))
    r_h_out = 0.5 * hollow.shaft.sections[0].outer_diameter
    ax_h = (pos[25] - pos[21]) / np.linalg.norm(pos[25] - pos[21])
    moving.append(gear(pos[19], ax_h, -to_wheel, g.r_G, z_g, width, r_h_out, col["gears"], 19, helix=-g.beta,
                       gap_toward=True))

    shaft(hollow, col["hollow_shaft"])
    h = p.hollow_shaft
    ro21, w21 = disc_size(h.disc_21_mass, h.disc_21_polar_inertia, r_h_out, rho)
    ro25, w25 = disc_size(h.disc_25_mass, h.disc_25_polar_inertia, r_h_out, rho)
    # disc clutch half beside the gear face (its centre in the gear plane would hide it in the wheel)
    moving.append(tube(pos[21] + 0.5 * width * ax_h, ax_h, w21, ro21, r_h_out, 21, 21, col["clutches"], tiles, 6))
    moving.append(tube(pos[25] - 0.5 * w25 * ax_h, ax_h, w25, ro25, r_h_out, 25, 25, col["clutches"], tiles, 6))

    shaft(wheelset, col["axle"], stripes=4)
    w = p.wheelset
    r_axle = 0.5 * w.axle_diameter
    r_wheel = p.wheel_rail.r
    w_wheel = w.wheel_mass / (rho * np.pi * (r_wheel ** 2 - r_axle ** 2))
    mid = pos[29]
    for node in dofs.WHEEL_NODES:
        inward = np.sign(np.dot(mid - pos[node], ax_h)) * ax_h  # towards the track centre
        moving.append(tube(pos[node] - 0.5 * w_wheel * ax_h, ax_h, w_wheel, r_wheel, r_axle, node, node,
                           col["wheels"], 48, 8))
        flange_at = pos[node] + 0.5 * w_wheel * inward
        moving.append(tube(flange_at, inward, 0.025, r_wheel + 0.03, r_axle, node, node, col["wheels"], 48))
    # claw clutch: pins from the disc at node 25 to the wheel at node 30
    wheel_face = pos[30] - np.sign(np.dot(pos[30] - pos[25], ax_h)) * 0.5 * w_wheel * ax_h
    start = pos[25] + 0.5 * w25 * ax_h
    e1 = np.cross(ax_h, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(ax_h, e1)
    for k in range(6):
        c = 0.8 * ro25 * (np.cos(k * np.pi / 3) * e1 + np.sin(k * np.pi / 3) * e2)
        L = float(np.dot(wheel_face - start, ax_h))
        moving.append(tube(start + c, ax_h, L, 0.025, 0.0, 25, 30, col["clutches"], 8))

    # axle boxes on the journals, primary springs up to the frame, silent blocks
    y_frame = max(max(pt[1] for pt in (p.layout.silent_block_A, p.layout.silent_block_B)) + 0.05,
                  pos[27][1] + 0.35) + 0.05
    for node in dofs.JOURNAL_NODES:
        moving.append(box(pos[node], (0.18, 0.25, 0.30), col["axle_boxes"], node))
        top = pos[node] + [0.0, 0.125, 0.0]
        moving.append(tube(top, [0, 1, 0], y_frame - top[1], 0.06, 0.0, node, GROUND_ROW, col["springs"], 12))
    blocks = (p.layout.silent_block_A, p.layout.silent_block_B, p.layout.silent_block_C)
    for pt in blocks:  # stator side (bottom) on node 20, frame side (top) fixed
        moving.append(tube(np.asarray(pt) - [0, 0.04, 0], [0, 1, 0], 0.08, 0.06, 0.0, 20, GROUND_ROW,
                           col["silent_blocks"], 16))

    # stator: the box of its inertia, and the gearbox housing around the gear pair (translucent)
    st = next(b for b in model.rigid if b.node == 20)
    edges = stator_box(st.mass, st.inertia)
    translucent = [box(pos[20], edges, col["stator"], 20)]
    e1g = to_wheel / np.linalg.norm(to_wheel)
    e2g = np.cross(ax_r, e1g)
    d_c = float(np.linalg.norm(to_wheel))
    module = 2.0 * g.r_P / tooth_numbers(g)[0]  # [m], from the pitch radius and tooth number
    rp, rg = g.r_P + 2.5 * module, g.r_G + 2.5 * module
    th = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    hull = np.concatenate([np.c_[rp * np.cos(th), rp * np.sin(th)], np.c_[d_c + rg * np.cos(th), rg * np.sin(th)]])
    hull = _convex_hull(hull)
    translucent.append(prism(hull, pos[16], e1g, e2g, ax_r, width + 0.06, col["stator"], 20))
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * 0.5 * edges + pos[20]
    for i, j in [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]:
        v = corners[j] - corners[i]
        moving.append(tube(corners[i], v / np.linalg.norm(v), float(np.linalg.norm(v)), 0.006, 0.0, 20, 20,
                           col["stator_edges"], 6))

    # fixed: rails, sleepers and the bogie frame outline
    static: list[Mesh] = []
    y_rail = pos[28][1] - r_wheel
    z0 = pos[28][2]
    for node in dofs.WHEEL_NODES:
        static.append(box([pos[node][0], y_rail - 0.086, z0], (0.072, 0.172, 2.0), col["rails"], GROUND_ROW))
    for z in z0 + 0.6 * np.arange(-1, 2):
        static.append(box([mid[0], y_rail - 0.172 - 0.1, z], (2.6, 0.2, 0.25), col["sleepers"], GROUND_ROW))
    xj = [pos[n][0] for n in dofs.JOURNAL_NODES]

    def beam(a, b):
        v = np.asarray(b, float) - np.asarray(a, float)
        static.append(tube(a, v / np.linalg.norm(v), float(np.linalg.norm(v)), 0.035, 0.0, GROUND_ROW, GROUND_ROW,
                           col["bogie_frame"], 8))

    z_lo = min(z0 - 0.8, min(pt[2] for pt in blocks) - 0.3)
    z_hi = max(z0 + 0.8, max(pt[2] for pt in blocks) + 0.3)
    for x in xj:
        beam([x, y_frame, z_lo], [x, y_frame, z_hi])
    for z in sorted({round(pt[2], 9) for pt in blocks}):
        beam([xj[0], y_frame, z], [xj[1], y_frame, z])
    for pt in blocks:
        beam([pt[0], pt[1] + 0.04, pt[2]], [pt[0], y_frame, pt[2]])
    return merge(moving), merge(translucent), merge(static)


def _cross2(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _convex_hull(pts: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (monotone chain)."""
    P = sorted(map(tuple, np.round(pts, 12)))

    def half(points):
        out: list = []
        for q in points:
            while len(out) >= 2 and _cross2(np.subtract(out[-1], out[-2]), np.subtract(q, out[-2])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(P), half(P[::-1])
    return np.array(lower[:-1] + upper[:-1])
