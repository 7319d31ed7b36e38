"""An X display for Exudyn's OpenGL renderer: the one in DISPLAY, else a virtual one (Xvfb).

Exudyn's renderer (GLFW + OpenGL) needs an X display. `x_display()` yields one: the existing
DISPLAY if an X server answers there, else an Xvfb started here (``-displayfd``: Xvfb picks a
free display number and reports it; it is stopped when the block ends, and it dies with this
process if Python is killed). Before the renderer starts, the display and an OpenGL context on it
are checked through Xlib/GLX, because a renderer that fails to start can abort the interpreter.
Missing pieces are one-line `DriveInputError` messages that say what to install.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import select
import shutil
import signal
import subprocess
import tempfile
import time
from contextlib import contextmanager

from ..errors import DriveInputError

INSTALL_HINT = "install Xvfb and Mesa's software OpenGL (Debian/Ubuntu: apt-get install xvfb xauth libgl1-mesa-dri)"


class DisplayError(DriveInputError):
    """No display for the renderer; the message says what to install or set."""


def _lib(name: str, fallback: str):
    path = ctypes.util.find_library(name) or fallback
    try:
        return ctypes.CDLL(path)
    except OSError:
        return None


def display_answers(name: str) -> bool:
    """Does an X server accept a connection on display ``name`` (e.g. ``":0"``)?"""
    x11 = _lib("X11", "libX11.so.6")
    if x11 is None:
        return False
    x11.XOpenDisplay.restype, x11.XOpenDisplay.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    d = x11.XOpenDisplay(name.encode())
    if not d:
        return False
    x11.XCloseDisplay(d)
    return True


def opengl_problem(name: str) -> str | None:
    """None if an OpenGL (GLX) context can be made on display ``name``, else why not."""
    x11, gl = _lib("X11", "libX11.so.6"), _lib("GL", "libGL.so.1")
    if x11 is None or gl is None:
        return "libGL/libX11 not found"
    vp = ctypes.c_void_p
    x11.XOpenDisplay.restype, x11.XOpenDisplay.argtypes = vp, [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [vp]
    x11.XDefaultScreen.argtypes = [vp]
    x11.XFree.argtypes = [vp]
    gl.glXChooseVisual.restype, gl.glXChooseVisual.argtypes = vp, [vp, ctypes.c_int, ctypes.POINTER(ctypes.c_int)]
    gl.glXCreateContext.restype, gl.glXCreateContext.argtypes = vp, [vp, vp, vp, ctypes.c_int]
    gl.glXDestroyContext.argtypes = [vp, vp]
    d = x11.XOpenDisplay(name.encode())
    if not d:
        return f"no X server answers on display {name}"
    try:
        attribs = (ctypes.c_int * 5)(4, 12, 24, 5, 0)  # GLX_RGBA, GLX_DEPTH_SIZE 24, GLX_DOUBLEBUFFER, None
        vi = gl.glXChooseVisual(d, x11.XDefaultScreen(d), attribs)
        if not vi:
            return f"display {name} offers no OpenGL (GLX) visual"
        ctx = gl.glXCreateContext(d, vi, None, 1)
        x11.XFree(vi)
        if not ctx:
            return f"no OpenGL context on display {name} (Mesa's DRI driver missing?)"
        gl.glXDestroyContext(d, ctx)
        return None
    finally:
        x11.XCloseDisplay(d)


def _die_with_parent():  # runs in the child before exec (Linux): SIGTERM when the parent dies
    libc = _lib("c", "libc.so.6")
    if libc is not None and hasattr(libc, "prctl"):
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def screen_size(window: tuple[int, int]) -> tuple[int, int]:
    """An Xvfb screen that holds the window, in multiples of 480 pixels: at 96 dpi its size in mm is
    then whole, so GLFW sees a content scale of exactly 1 (no font-scaling message in the frames)."""
    return tuple(480 * max(-(-(int(n) + 64) // 480), m) for n, m in zip(window, (3, 2)))


def start_xvfb(size: tuple[int, int] = (1440, 960), timeout: float = 20.0) -> tuple[subprocess.Popen, str]:
    """Start Xvfb (screen ``size`` pixels at 96 dpi) on a free display; return (process, display name)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        raise DisplayError(f"no display for the renderer: DISPLAY is not set and Xvfb is not installed; {INSTALL_HINT}")
    r, w = os.pipe()
    log = tempfile.TemporaryFile()  # Xvfb's messages (a pipe could fill up and block it)
    try:
        proc = subprocess.Popen([exe, "-displayfd", str(w), "-screen", "0", f"{size[0]}x{size[1]}x24",
                                 "-dpi", "96", "-nolisten", "tcp", "-noreset"], pass_fds=(w,), stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=log, preexec_fn=_die_with_parent)
    finally:
        os.close(w)
    buf, t_end = b"", time.monotonic() + timeout
    try:
        while not buf.endswith(b"\n"):  # read the whole line: Xvfb exits if its newline cannot be written
            left = t_end - time.monotonic()
            if left <= 0 or not select.select([r], [], [], left)[0]:
                break
            chunk = os.read(r, 64)
            if not chunk:
                break
            buf += chunk
    finally:
        os.close(r)
    number = buf.decode(errors="replace").strip()
    if not number.isdigit():
        stop_xvfb(proc)
        log.seek(0)
        lines = [x.strip() for x in log.read().decode(errors="replace").splitlines() if x.strip() not in ("", "(EE)")]
        why = lines[-1] if lines else "no answer"
        log.close()
        raise DisplayError(f"virtual display (Xvfb) did not start within {timeout:g} s: {why}")
    log.close()  # Xvfb keeps writing to its (now unnamed) file
    return proc, f":{number}"


def stop_xvfb(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


@contextmanager
def x_display(window: tuple[int, int] = (800, 600), use_existing: bool = True):
    """Yield the name of a display for a render window of ``window`` pixels (DISPLAY is set to it
    inside the block).

    The existing DISPLAY when an X server answers there (and ``use_existing``), else a virtual
    display started here and stopped afterwards. Raises `DisplayError` (one line) when there is
    none or OpenGL does not work on it.
    """
    old = os.environ.get("DISPLAY")
    proc = None
    if use_existing and old and display_answers(old):
        name = old
    else:
        proc, name = start_xvfb(screen_size(window))
    try:
        os.environ["DISPLAY"] = name
        problem = opengl_problem(name)
        if problem is not None:
            raise DisplayError(f"renderer cannot start: {problem}; {INSTALL_HINT}")
        yield name
    finally:
        if old is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = old
        if proc is not None:
            stop_xvfb(proc)
