"""Graphics and headless rendering of the Exudyn drive: drawn to scale, moving with the nodes, rendered without a screen.

Run with ``-W error::DeprecationWarning``: the graphics and the renderer use current Exudyn names only.
"""
import contextlib
import io
import os
import stat
import warnings
from pathlib import Path

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

from exudyn_drive.analysis.modes import undamped_modes  # noqa: E402
from exudyn_drive.drive.model import DriveModel  # noqa: E402
from exudyn_drive.errors import DriveInputError  # noqa: E402
from exudyn_drive.multibody.system import build_exudyn  # noqa: E402
from exudyn_drive.multibody.display import screen_size  # noqa: E402
from exudyn_drive.multibody.graphics import COLOURS, add_graphics  # noqa: E402
from exudyn_drive.multibody.graphics_parts import build_meshes, stator_box  # noqa: E402
from exudyn_drive.multibody.graphics_mesh import rot_xyz  # noqa: E402
from exudyn_drive.multibody.items import DriveItems  # noqa: E402
from exudyn_drive.multibody.render import (colour_fractions, is_blank, render_frames,  # noqa: E402
                                           states_from_solution_file, write_gif)
from exudyn_drive.multibody.settings import solver_settings as simulation_settings  # noqa: E402

HAVE_XVFB = any(os.access(os.path.join(p, "Xvfb"), os.X_OK) for p in os.environ.get("PATH", "").split(os.pathsep))
# the components whose colours a frame of the default drive must show (greys cannot be told by hue)
SHOWN = ("rotor_shaft", "packet", "rings", "gears", "stator", "hollow_shaft", "clutches", "wheels", "rails")


def drive_with_graphics(model, **options):
    """Today's build wrapped in DriveItems (paper node -> Exudyn node), graphics added, assembled."""
    d = build_exudyn(model)
    g = add_graphics(d.mbs, model, d.items, **options)
    d.mbs.Assemble()
    return d, g


@pytest.fixture(scope="module")
def drawn(model):
    return drive_with_graphics(model, scale=1.0)


def _q0(d):
    return np.asarray(d.mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))


def _points(data: dict) -> np.ndarray:
    return np.asarray(data["points"]).reshape(-1, 3)


# ---- drawn to scale (geometry from the data, checked against closed forms) ----
def _tagged(model, name):
    """Vertices of one component: its colour given a unique alpha (the stripes change only the RGB)."""
    moving, translucent, static = build_meshes(model, {name: (0.5, 0.5, 0.5, 0.123)})
    for mesh in (moving, translucent, static):
        sel = np.isclose(mesh.colors[:, 3], 0.123)
        if sel.any():
            return mesh.points[sel], mesh.anchors[sel]
    raise AssertionError(name)


def _radius_about(points, p0, axis):
    a = np.asarray(axis) / np.linalg.norm(axis)
    r = points - p0
    axial = r @ a
    return np.linalg.norm(r - np.outer(axial, a), axis=1), axial


def test_shaft_sections_are_cylinders_of_their_diameters(model):
    pos = model.geometry.positions
    rotor = model.bodies[0]
    pts, anchors = _tagged(model, "rotor_shaft")
    radius, axial = _radius_about(pts, pos[1], pos[16] - pos[1])
    length = np.linalg.norm(pos[16] - pos[1])
    x = np.array([np.dot(pos[n] - pos[1], (pos[16] - pos[1]) / length) for n in rotor.nodes])
    secs = rotor.shaft.sections
    for k, xk in enumerate(x):  # at every node: the radii of the sections that meet there, and no other
        here = np.abs(axial - xk) < 1e-9
        meet = {0.0} | {round(0.5 * secs[e].outer_diameter, 12) for e in (k - 1, k) if 0 <= e < len(secs)}
        assert set(np.round(radius[here], 12)) == meet, (rotor.nodes[k], meet)
    assert not np.any((np.abs(axial[:, None] - x[None, :]) > 1e-9).all(axis=1))  # no point between the nodes


def test_packet_bodies_have_the_data_mass_and_polar_inertia(model, params):
    """The drawn packet disc, read back from the mesh (radii, width), as a steel hollow cylinder:
    m = rho pi (ro^2 - ri^2) w and J = m (ro^2 + ri^2) / 2 reproduce the data (closed forms)."""
    pos = model.geometry.positions
    pts, anchors = _tagged(model, "packet")
    r = params.rotor
    for node in (6, 8, 10):
        mine = pts[anchors == node]
        radius, axial = _radius_about(mine, pos[node], pos[16] - pos[1])
        ro, ri, w = radius.max(), radius.min(), np.ptp(axial)
        m = params.steel.density * np.pi * (ro ** 2 - ri ** 2) * w
        assert m == pytest.approx(r.packet_body_mass, rel=1e-9)
        assert m * (ro ** 2 + ri ** 2) / 2 == pytest.approx(r.packet_body_polar_inertia, rel=1e-9)


def test_gears_are_discs_of_the_pitch_radii_and_mesh(model, params):
    pos, g = model.geometry.positions, params.gear
    pts, anchors = _tagged(model, "gears")
    for node, r_pitch in ((16, g.r_P), (19, g.r_G)):
        radius, _ = _radius_about(pts[anchors == node], pos[node], [1.0, 0.0, 0.0])
        tip, root = radius.max(), np.sort(np.unique(np.round(radius, 12)))
        module = tip - r_pitch  # addendum = one module
        teeth = 2 * r_pitch / module
        assert teeth == pytest.approx(round(teeth), abs=1e-9)  # a whole number of teeth on the pitch circle
        assert round(teeth) == (g.z_P if node == 16 else g.z_G)  # the data's tooth numbers (23, 81)
        assert root[1] < r_pitch < tip
    # the pitch circles touch: centre distance r_P + r_G (data: layout.point_19, to its 0.01 mm)
    assert np.linalg.norm(pos[19] - pos[16]) == pytest.approx(g.r_P + g.r_G, abs=2e-5)


def test_gears_are_drawn_without_tooth_numbers_in_the_data():
    from exudyn_drive.parameters import load_parameters

    m = DriveModel.build(load_parameters(overrides={"gear": {"z_P": 0, "z_G": 0}}))  # 0 = not given
    pts, anchors = _tagged(m, "gears")
    radius, _ = _radius_about(pts[anchors == 16], m.geometry.positions[16], [1.0, 0.0, 0.0])
    assert radius.max() - m.params.gear.r_P == pytest.approx(0.01, rel=0.15)  # a nominal module


def test_wheels_stand_on_the_rails(model, params):
    pos = model.geometry.positions
    wheel_pts, wheel_anchor = _tagged(model, "wheels")
    rail_pts, _ = _tagged(model, "rails")
    r = params.wheel_rail.r
    for node in (28, 30):
        radius, _ = _radius_about(wheel_pts[wheel_anchor == node], pos[node], [1.0, 0.0, 0.0])
        assert np.isclose(radius, r, rtol=1e-12).any()  # the tread at the rolling radius
        head = rail_pts[np.abs(rail_pts[:, 0] - pos[node][0]) < 0.05]
        assert head[:, 1].max() == pytest.approx(pos[node][1] - r, abs=1e-12)  # rail top at the contact point


def test_stator_box_has_the_data_inertia(params):
    s = params.stator
    a, b, c = stator_box(s.m_S, (s.I_xx, s.I_yy, s.I_zz))
    # homogeneous box: I_xx = m (b^2 + c^2) / 12, ... (textbook)
    assert s.m_S * (b * b + c * c) / 12 == pytest.approx(s.I_xx, rel=1e-12)
    assert s.m_S * (a * a + c * c) / 12 == pytest.approx(s.I_yy, rel=1e-12)
    assert s.m_S * (a * a + b * b) / 12 == pytest.approx(s.I_zz, rel=1e-12)


# ---- the drawing moves with the nodes ----
def test_rotations_are_exudyns_tait_bryan_matrices():
    from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

    angles = np.random.default_rng(1).uniform(-2, 2, (20, 3))
    ours = rot_xyz(angles)
    for a, R in zip(angles, ours):
        np.testing.assert_allclose(R, RotXYZ2RotationMatrix(a), atol=1e-15)


def test_vertices_follow_their_node_magnified(drawn, model):
    """A displacement and a rotation of the pinion node 16 move the points drawn at node 16 rigidly,
    magnified by the scale (rotation by Exudyn's own Tait-Bryan matrix), and nothing else."""
    from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

    d, g = drawn
    q0 = _q0(d)
    g.scale, g.without_rolling = 50.0, False  # (a single node's turn has a share in the rolling mode)
    base = _points(g.graphics_data(q0)[0])
    q = q0.copy()
    i16 = d.mbs.GetNodeODE2Index(d.items.nodes[16])
    q[i16 + 1] += 1e-4  # pinion node up by 0.1 mm
    q[i16 + 3] += 2e-3  # and turned about the axle direction
    moved = _points(g.graphics_data(q)[0])
    g.scale, g.without_rolling = 1.0, True
    at16 = g.vertex_anchors()[0] == 16
    assert at16.sum() > 1000  # the pinion and the ends of the shaft sections at node 16
    c = model.geometry.positions[16]
    expected = c + [0.0, 50 * 1e-4, 0.0] + (base[at16] - c) @ RotXYZ2RotationMatrix([50 * 2e-3, 0, 0]).T
    np.testing.assert_allclose(moved[at16], expected, atol=1e-12)
    np.testing.assert_allclose(moved[~at16], base[~at16], atol=1e-12)


def test_gearbox_wheel_turns_with_the_stator_and_phi_19(drawn, model):
    """Eq. (15): the wheel centre moves as a point of the stator; phi_19 turns it about its axis on top."""
    d, g = drawn
    q0 = _q0(d)
    q = q0.copy()
    i20, i19 = d.mbs.GetNodeODE2Index(d.items.nodes[20]), d.mbs.GetNodeODE2Index(d.items.nodes[19])
    turn = np.array([1e-3, -2e-3, 5e-4])
    q[i20 + 3: i20 + 6] += turn
    q[i19] += 3e-3
    g.without_rolling = False
    t, R = g.poses(q)
    g.without_rolling = True
    from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

    A20 = RotXYZ2RotationMatrix(turn)
    np.testing.assert_allclose(t[19], (A20 - np.eye(3)) @ (model.geometry.positions[19] - model.geometry.positions[20]),
                               atol=1e-15)
    np.testing.assert_allclose(R[19], RotXYZ2RotationMatrix(turn + [3e-3, 0, 0]), atol=1e-15)


def test_rigid_rolling_is_left_out_and_elastic_modes_are_kept(drawn, model):
    """The rolling mode psi (eq. 37) draws no motion; an elastic mode, M-orthogonal to psi, is drawn whole."""
    d, g = drawn
    q0 = _q0(d)
    modes = undamped_modes(model)  # scipy eigh on (K, M): independent of the graphics
    assert modes.n_rigid == 1
    rolling = d.P @ modes.shapes[:, 0]
    assert np.abs(g.displacements(q0 + 1e-2 * rolling)).max() < 1e-12
    g.without_rolling = False
    assert np.abs(g.displacements(q0 + 1e-2 * rolling)).max() > 1e-4
    elastic = d.P @ modes.shapes[:, 5]
    raw = g.displacements(q0 + 1e-2 * elastic)
    g.without_rolling = True
    np.testing.assert_allclose(g.displacements(q0 + 1e-2 * elastic), raw, atol=1e-12 * np.abs(raw).max())


def test_reduced_bodies_are_drawn_from_their_boundary_nodes(model):
    """Craig-Bampton bodies keep only their coupling nodes: the others are drawn between them."""
    d = build_exudyn(model, bodies="craig_bampton")
    assert 4 not in d.items.nodes and 3 in d.items.nodes and 6 in d.items.nodes  # rotor node 4 lies between B1 (3) and the packet (6)
    g = add_graphics(d.mbs, model, d.items, without_rolling=False)
    d.mbs.Assemble()
    q = _q0(d)
    q[d.mbs.GetNodeODE2Index(d.items.nodes[6]) + 2] += 1e-3  # node 6 sideways by 1 mm
    D = g.displacements(q)
    x = {n: model.geometry.positions[n][0] for n in (3, 4, 5, 6)}
    for n in (4, 5):  # linear between node 3 (at rest) and node 6
        assert D[n, 2] == pytest.approx(1e-3 * (x[n] - x[3]) / (x[6] - x[3]), rel=1e-12)
    assert len(g.graphics_data(q)[0]["points"]) == len(g.graphics_data(_q0(d))[0]["points"]) > 0


def test_graphics_cost_nothing_while_solving_without_a_renderer(drawn):
    d, g = drawn
    calls = []
    original = g.graphics_data
    g.graphics_data = lambda q: calls.append(1) or original(q)
    try:
        sim = simulation_settings(2e-4, 1e-5, 1e-4)
        with contextlib.redirect_stdout(io.StringIO()):
            exu.SolveDynamic(d.mbs, sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    finally:
        g.graphics_data = original
        d.mbs.Assemble()  # back to the initial state for the other tests
    assert calls == []


# ---- headless rendering ----
@pytest.fixture(scope="module")
def rendered(model, tmp_path_factory):
    """A 2 ms short circuit written to an Exudyn solution file, rendered from it without a screen."""
    if not HAVE_XVFB:
        pytest.skip("Xvfb not installed (Debian: xvfb xauth libgl1-mesa-dri)")
    root = tmp_path_factory.mktemp("render")
    d, g = drive_with_graphics(model, scale=200.0)
    sim = simulation_settings(2e-3, 1e-5, 1e-4)
    sim.solution.file.write = True
    sim.solution.file.name = str(root / "solution" / "coordinatesSolution.txt")
    sim.solution.file.writePeriod = 1e-3
    with contextlib.redirect_stdout(io.StringIO()):
        exu.SolveDynamic(d.mbs, sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    states = states_from_solution_file(sim.solution.file.name)
    d.SC.visualizationSettings.view0.scene.drawCoordinateSystem = 0  # its red, green, blue arrows are no part
    mp = pytest.MonkeyPatch()
    mp.delenv("DISPLAY", raising=False)  # no screen: the renderer must get a virtual display
    try:
        timings = {}
        frames = render_frames(d.SC, d.mbs, states, root / "frames", timings=timings, caption=g.caption())
    finally:
        mp.undo()
    return frames, states, timings, root


def test_a_frame_rendered_without_a_screen_shows_the_drive(rendered):
    frames, states, timings, _ = rendered
    assert [t for t, _ in states] == pytest.approx([0.0, 1e-3, 2e-3])
    assert [f.name for f in frames] == ["frame00000.png", "frame00001.png", "frame00002.png"]
    assert not is_blank(frames[0])
    shares = colour_fractions(frames[0])
    # every component's colour covers a part of the picture (measured 0.1 % ... 8 %; rotor shaft and
    # hollow shaft are mostly hidden inside the packet, the stator and the gearbox wheel)
    for name in SHOWN:
        assert shares[name] > 2e-4, (name, shares)
    assert timings["frames"] == 3 and timings["size"] == [800, 600]


def test_the_magnified_deformation_changes_the_picture(rendered):
    frames, *_ = rendered
    from PIL import Image

    first, last = (np.asarray(Image.open(f).convert("RGB")).astype(int) for f in (frames[0], frames[-1]))
    changed = np.any(first != last, axis=-1)
    changed[:70, :] = False  # Exudyn's time display and the caption
    assert changed.mean() > 0.01  # x 200: the stator, rotor and wheelset visibly move


def test_an_empty_scene_is_blank_and_has_no_drive_colours(tmp_path, monkeypatch):
    """The checks above can fail: the same renderer on a system without the drive's graphics."""
    if not HAVE_XVFB:
        pytest.skip("Xvfb not installed")
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mbs.CreateGround()
    mbs.Assemble()
    SC.visualizationSettings.view0.scene.drawCoordinateSystem = 0
    monkeypatch.delenv("DISPLAY", raising=False)
    frames = render_frames(SC, mbs, [(0.0, np.zeros(0))], tmp_path / "empty")
    assert max(colour_fractions(frames[0]).values()) < 1e-5


def test_an_animated_gif_of_the_frames(rendered):
    frames, _, _, root = rendered
    from PIL import Image

    gif = write_gif(frames, root / "drive.gif", fps=10)
    with Image.open(gif) as im:
        assert im.n_frames == len(frames)
        assert im.info["duration"] == 100
        im.seek(1)
        frame = np.asarray(im.convert("RGB"))
    assert not is_blank(frame)
    assert colour_fractions(frame)["wheels"] > 1e-3


# ---- bad input: one line, no output ----
def _one_line(err):
    assert "\n" not in str(err.value), str(err.value)
    return str(err.value)


def test_zero_frames_is_a_one_line_error_and_writes_nothing(drawn, tmp_path):
    d, _ = drawn
    with pytest.raises(DriveInputError) as err:
        render_frames(d.SC, d.mbs, [], tmp_path / "out")
    assert "frames = 0" in _one_line(err)
    assert not (tmp_path / "out").exists()
    with pytest.raises(DriveInputError) as err:
        write_gif([], tmp_path / "a.gif")
    assert "frames = 0" in _one_line(err) and not (tmp_path / "a.gif").exists()


def test_wrong_coordinate_count_is_a_one_line_error(drawn, tmp_path):
    d, _ = drawn
    with pytest.raises(DriveInputError) as err:
        render_frames(d.SC, d.mbs, [(0.0, np.zeros(5))], tmp_path / "out")
    assert "expected" in _one_line(err) and not (tmp_path / "out").exists()


def test_unwritable_folder_is_a_one_line_error(drawn, tmp_path):
    d, _ = drawn
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(DriveInputError) as err:
        render_frames(d.SC, d.mbs, [(0.0, _q0(d))], blocker / "frames")
    assert "not writable" in _one_line(err)
    assert blocker.read_text() == "not a folder"


def _fake_xvfb(folder: Path, script: str) -> None:
    exe = folder / "Xvfb"
    exe.write_text("#!/bin/sh\n" + script)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)


@pytest.mark.parametrize("case", ["not installed", "fails to start"])
def test_a_display_that_cannot_start_is_a_one_line_error_with_no_output(drawn, tmp_path, monkeypatch, case):
    d, _ = drawn
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    if case == "fails to start":
        _fake_xvfb(bin_dir, 'echo "(EE) Fatal server error: no screens found" >&2\nexit 1\n')
    monkeypatch.setenv("PATH", str(bin_dir))
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(DriveInputError) as err:
        render_frames(d.SC, d.mbs, [(0.0, _q0(d))], tmp_path / "out")
    msg = _one_line(err)
    if case == "not installed":
        assert "Xvfb is not installed" in msg and "xvfb xauth libgl1-mesa-dri" in msg
    else:
        assert "did not start" in msg and "no screens found" in msg
    assert not (tmp_path / "out").exists()
    assert "DISPLAY" not in os.environ


def test_bad_graphics_options_are_one_line_errors(model, drawn):
    d, _ = drawn
    items = d.items
    for kw, word in (({"scale": -1}, "scale"), ({"scale": "big"}, "scale"), ({"relative_to": "static"}, "relative_to"),
                     ({"tiles": 2}, "tiles")):
        with pytest.raises(DriveInputError) as err:
            add_graphics(d.mbs, model, items, **kw)
        assert _one_line(err).startswith(word)
    with pytest.raises(DriveInputError) as err:
        add_graphics(d.mbs, model, DriveItems(nodes={1: 0}))
    assert "node 20" in _one_line(err)


def test_virtual_screen_is_whole_millimetres_at_96_dpi():
    for window in ((800, 600), (1920, 1080), (16, 16)):
        w, h = screen_size(window)
        assert w >= window[0] and h >= window[1]
        assert (w * 25.4 / 96) == pytest.approx(round(w * 25.4 / 96)) and (h * 25.4 / 96) == pytest.approx(
            round(h * 25.4 / 96))


def test_colours_are_rgba():
    for name, c in COLOURS.items():
        assert len(c) == 4 and all(0 <= x <= 1 for x in c), name


@pytest.fixture(autouse=True)
def _deprecations_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        yield
