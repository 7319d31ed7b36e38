"""Frames of the drive through Exudyn's own OpenGL renderer, without a screen; an animated GIF.

`render_frames(SC, mbs, states, out_dir)` shows each state (time, ODE2 coordinates) in Exudyn's
visualization state and lets Exudyn's renderer draw it (`SC.renderer.RedrawAndGetImage`); the
PNG files are written with Pillow. States come from a run (`states_from_run`), from a solution
file (`states_from_solution_file`) or from a mode shape (`animate_mode`). The display is the
existing DISPLAY or a virtual one (`display.x_display`). Bad input (no states, a wrong
coordinate count, an unwritable folder, no display) is a one-line `DriveInputError` before any
file is written; frames land in the folder all together or not at all.
"""
from __future__ import annotations

import os
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..errors import DriveInputError
from ..files import TMP_PREFIX, atomic_path
from .display import x_display
from .graphics_parts import COLOURS

DEFAULT_SIZE = (800, 600)
DEFAULT_VIEW = (25.0, 35.0)  # camera azimuth from +z (forward) towards +x (axle), elevation [deg]


def view_rotation(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Exudyn's ``modelRotation`` for a camera at (azimuth, elevation) looking at the drive, y up."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    z = np.array([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)])
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.array([x, np.cross(z, x), z]).T  # columns: screen axes in S


def set_render_look(SC, size=DEFAULT_SIZE) -> None:
    """Visualization settings for frames: only the drive's graphics, time shown, window size."""
    v = SC.visualizationSettings
    v.view0.window.renderWindowSize = [int(size[0]), int(size[1])]
    for group in (v.nodes, v.connectors, v.markers, v.loads, v.sensors):
        group.show = False
    v.general.showSolverInformation = False
    v.general.showHelpOnStartup = 0
    v.general.rendererStartupTimeout = 30000  # ms; a busy machine needs more than the default 2.5 s
    v.general.autoFitScene = False  # the view is zoomed once, on the first state


def _check_size(size) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in size)
        ok = all(float(x) == int(x) for x in size) and 16 <= w <= 4096 and 16 <= h <= 4096
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise DriveInputError(f"size = {size!r}: expected (width, height) in pixels, 16 ... 4096 each")
    return w, h


def _check_states(mbs, states) -> list[tuple[float, np.ndarray]]:
    out = list(states)
    if not out:
        raise DriveInputError("frames = 0: nothing to render; expected at least one state (time, coordinates)")
    n = mbs.systemData.ODE2Size()
    for k, (t, q) in enumerate(out):
        q = np.asarray(q, dtype=float)
        if q.shape != (n,) or not np.all(np.isfinite(q)) or not np.isfinite(t):
            raise DriveInputError(f"state {k}: {q.shape[0] if q.ndim == 1 else q.shape} coordinates at t = {t!r}; "
                                  f"expected {n} finite ODE2 coordinates of this mbs and a finite time")
        out[k] = (float(t), q)
    return out


def writable_folder(out_dir) -> tuple[Path, bool]:
    """Create ``out_dir`` if needed and prove it writable; (path, created here)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise DriveInputError(f"output folder {str(out)!r}: exists and is not a folder")
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=f"{TMP_PREFIX}write-test-"):
            pass
    except OSError as e:
        raise DriveInputError(f"output folder {str(out)!r}: not writable ({e.strerror or e})") from None
    return out, created


@contextmanager
def running_renderer(SC, size=DEFAULT_SIZE, view=DEFAULT_VIEW):
    """Exudyn's renderer started on a usable display (existing or virtual), stopped afterwards."""
    import exudyn as exu

    w, h = _check_size(size)
    set_render_look(SC, (w, h))
    with x_display((w, h)):
        try:
            started = SC.renderer.Start()
        except exu.InternalError as e:  # e.g. a start-up timeout
            SC.renderer.Stop()
            raise DriveInputError(f"Exudyn renderer did not start: {' '.join(str(e).split())[:200]}") from None
        if not started:
            raise DriveInputError("Exudyn renderer did not start (SC.renderer.Start() returned False)")
        try:
            state = SC.renderer.GetState()
            state["modelRotation"] = view_rotation(*view).tolist()
            SC.renderer.SetState(state)
            yield SC.renderer
        finally:
            SC.renderer.Stop()


def show_state(SC, mbs, t: float, q: np.ndarray) -> None:
    """Put (t, q) into the visualization state and ask for a redraw (the graphics user function reads it)."""
    import exudyn as exu

    vis = exu.ConfigurationType.Visualization
    mbs.systemData.SetODE2Coordinates(q, configuration=vis)
    mbs.systemData.SetTime(t, configurationType=vis)
    SC.renderer.SendRedrawSignal()


def render_frames(SC, mbs, states, out_dir, size=DEFAULT_SIZE, view=DEFAULT_VIEW, zoom: float = 0.9,
                  caption: str | None = None, prefix: str = "frame", compress_level: int = 1,
                  timings: dict | None = None) -> list[Path]:
    """Render every (t, q_ode2) of ``states`` to ``out_dir/<prefix>00000.png`` ...; return the paths.

    The camera looks from ``view`` = (azimuth, elevation) [deg]; it is fitted to the first state
    and ``zoom`` < 1 moves it closer. ``caption`` (e.g. `DriveGraphics.caption()`) is written
    under Exudyn's time display.
    ``timings``, if given, receives the wall and CPU seconds of the start and per frame.
    """
    states = _check_states(mbs, states)
    w, h = _check_size(size)
    out, created = writable_folder(out_dir)
    from PIL import Image, ImageDraw, ImageFont

    tmp: list[Path] = []
    paths = [out / f"{prefix}{k:05d}.png" for k in range(len(states))]
    font = ImageFont.load_default(size=14) if caption else None
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        with running_renderer(SC, (w, h), view) as renderer:
            show_state(SC, mbs, *states[0])
            renderer.ZoomAll()
            renderer.RedrawAndGetImage()  # performs the zoom-all
            state = renderer.GetState()
            state["zoom"] *= float(zoom)
            renderer.SetState(state)
            c1, w1 = time.process_time(), time.perf_counter()
            for (t, q), path in zip(states, paths):
                show_state(SC, mbs, t, q)
                image = renderer.RedrawAndGetImage()
                fd, name = tempfile.mkstemp(dir=out, prefix=f"{TMP_PREFIX}{path.stem}.", suffix=".png")
                os.close(fd)
                tmp.append(Path(name))
                picture = Image.fromarray(np.asarray(image))
                if caption:
                    ImageDraw.Draw(picture).text((10, 44), caption, fill=(0, 0, 0), font=font)
                picture.save(name, compress_level=compress_level)
            c2, w2 = time.process_time(), time.perf_counter()
        for name, path in zip(tmp, paths):
            os.chmod(name, 0o644)
            os.replace(name, path)
    except BaseException:
        for name in tmp:
            name.unlink(missing_ok=True)
        if created:
            try:
                out.rmdir()
            except OSError:
                pass
        raise
    if timings is not None:
        n = len(states)
        timings.update(start_wall_s=w1 - w0, start_cpu_s=c1 - c0, frame_wall_s=(w2 - w1) / n,
                       frame_cpu_s=(c2 - c1) / n, frames=n, size=[w, h])
    return paths


def write_gif(frames, path, fps: float = 10.0) -> Path:
    """An animated GIF (looping) of PNG frames (paths or RGB arrays), written atomically."""
    from PIL import Image

    frames = list(frames)
    if not frames:
        raise DriveInputError("frames = 0: an animated GIF needs at least one frame")
    if not (np.isfinite(fps) and 0 < fps <= 100):
        raise DriveInputError(f"fps = {fps!r}: expected frames per second in (0, 100]")
    images = [Image.open(f).convert("RGB") if not isinstance(f, np.ndarray) else Image.fromarray(f) for f in frames]
    path = Path(path)
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(round(1000 / fps)),
                       loop=0)
    return path


# ---- where the states come from ----
def states_from_run(t: np.ndarray, q_ode2: np.ndarray, frames: int) -> list[tuple[float, np.ndarray]]:
    """``frames`` states evenly spaced over a run: t (nt,), q_ode2 (n_ode2, nt) in Exudyn coordinates
    (from a `RunResult`: ``drive.P @ result.q``)."""
    if int(frames) != frames or frames < 1:
        raise DriveInputError(f"frames = {frames!r}: expected a number of frames >= 1")
    t = np.asarray(t, dtype=float)
    pick = np.unique(np.round(np.linspace(0, t.size - 1, int(frames))).astype(int))
    return [(float(t[k]), np.asarray(q_ode2)[:, k]) for k in pick]


def states_from_solution_file(path, frames: int | None = None) -> list[tuple[float, np.ndarray]]:
    """States from an Exudyn solution file (``simulationSettings.solution.file``): every row, or
    ``frames`` rows evenly spaced."""
    from exudyn.utilities import LoadSolutionFile

    if not Path(path).is_file():
        raise DriveInputError(f"solution file {str(path)!r}: not found")
    sol = LoadSolutionFile(str(path), verbose=False)
    data = np.atleast_2d(sol["data"])
    n = int(sol["columnsExported"][0])
    if data.shape[0] == 0:
        raise DriveInputError(f"solution file {str(path)!r}: has no rows")
    return states_from_run(data[:, 0], data[:, 1:1 + n].T, data.shape[0] if frames is None else frames)


def mode_states(base: np.ndarray, shape: np.ndarray, frames: int = 24, frequency_hz: float | None = None,
                cycles: float = 1.0) -> list[tuple[float, np.ndarray]]:
    """base + shape sin(2 pi k / frames), k = 0 ... frames * cycles - 1; the time is k / (frames f)
    with the mode's frequency f, else the phase in periods."""
    if int(frames) != frames or frames < 1:
        raise DriveInputError(f"frames = {frames!r}: expected a number of frames >= 1")
    n = max(1, int(round(frames * cycles)))
    per = 1.0 / frequency_hz if frequency_hz else 1.0
    return [(k / frames * per, base + shape * np.sin(2 * np.pi * k / frames)) for k in range(n)]


def animate_mode(SC, mbs, graphics, shape: np.ndarray, out_dir, frames: int = 24, amplitude: float = 1e-3,
                 frequency_hz: float | None = None, **render_options) -> list[Path]:
    """Frames of a mode shape (Exudyn ODE2 coordinates, e.g. ``drive.P @ modes.shapes[:, K]``) moving as a sine.

    The shape is scaled so that its largest point motion is ``amplitude`` metres; ``graphics.scale``
    magnifies it as for a run. Returns the PNG paths (`write_gif` turns them into an animation).
    """
    shape = np.real(np.asarray(shape, dtype=complex))
    if not (np.isfinite(amplitude) and amplitude > 0):
        raise DriveInputError(f"amplitude = {amplitude!r}: expected the mode's largest motion in m, > 0")
    base = graphics.base()
    size = graphics.motion_measure(base + shape)
    if not size > 0:
        raise DriveInputError("mode shape: it moves no drawn part (all zero on the drive's nodes)")
    states = mode_states(base, shape * (amplitude / size), frames, frequency_hz)
    return render_frames(SC, mbs, states, out_dir, **render_options)


# ---- is the picture the drive? ----
def _hsv(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rgb = np.asarray(rgb, dtype=float) / 255.0
    mx, mn = rgb.max(-1), rgb.min(-1)
    d = mx - mn
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    safe = np.where(d > 0, d, 1.0)
    hue = np.where(mx == r, (g - b) / safe % 6, np.where(mx == g, (b - r) / safe + 2, (r - g) / safe + 4)) * 60
    sat = np.where(mx > 0, d / np.where(mx > 0, mx, 1.0), 0.0)
    return np.where(d > 0, hue, -1.0), sat, mx


def colour_fractions(image, colours: dict | None = None, hue_tol: float = 14.0) -> dict[str, float]:
    """Share of the picture's pixels in each component's colour (hue within ``hue_tol`` degrees,
    saturation at least 40 % of the colour's own, as seen over a white background)."""
    from PIL import Image

    img = np.asarray(Image.open(image).convert("RGB")) if not isinstance(image, np.ndarray) else image[..., :3]
    code, count = np.unique(img.reshape(-1, 3).astype(np.int64) @ np.array([65536, 256, 1]), return_counts=True)
    hue, sat, val = _hsv(np.stack([code >> 16, (code >> 8) & 255, code & 255], -1))  # per distinct colour
    total = float(count.sum())
    out = {}
    for name, c in (colours or COLOURS).items():
        c = np.asarray(c, dtype=float)
        seen = c[3] * c[:3] + (1 - c[3]) * 1.0 if c.size == 4 else c
        h0, s0, _ = _hsv((seen * 255)[None, :])
        if s0[0] < 0.05:  # greys cannot be told by hue
            continue
        dh = np.abs((hue - h0[0] + 180) % 360 - 180)
        hit = (hue >= 0) & (dh <= hue_tol) & (sat >= 0.4 * s0[0]) & (val >= 0.12)
        out[name] = float(count[hit].sum() / total)
    return out


def is_blank(image, min_share: float = 0.02) -> bool:
    """True if less than ``min_share`` of the pixels differ from the picture's most common colour."""
    from PIL import Image

    img = np.asarray(Image.open(image).convert("RGB")) if not isinstance(image, np.ndarray) else image[..., :3]
    code = img.reshape(-1, 3).astype(np.int64) @ np.array([65536, 256, 1])  # one integer per colour
    values, counts = np.unique(code, return_counts=True)
    background = values[np.argmax(counts)]
    return bool(np.mean(code != background) < min_share)
