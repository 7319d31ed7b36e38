"""Shared by the reliability tests: one complete result with figures, computed once per session; waiting for
a moment of a running process; SIGINT as in an interactive process."""
import signal
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

_CACHE: dict[str, Path] = {}
RUN = ["run", "--engine", "matrix", "--t-end", "0.005"]


def previous_result(tmp_path_factory) -> Path:
    """A complete run folder (matrix engine, 0.005 s, the data's s0 = 0.005, figures): copy it, do not change it."""
    if "run" not in _CACHE:
        from exudyn_drive.cli import main

        out = tmp_path_factory.mktemp("previous") / "run"
        assert main(RUN + ["--out", str(out)]) == 0
        _CACHE["run"] = out
    return _CACHE["run"]


def wait_for(condition, proc, what: str, timeout: float = 180.0) -> None:
    """Poll until ``condition()``; fail if the process ends first or the timeout passes."""
    deadline = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"the run ended (status {proc.returncode}) before {what}")
        if time.monotonic() > deadline:
            pytest.fail(f"{what}: not within {timeout:g} s")
        time.sleep(0.002)


@contextmanager
def interactive_sigint():
    """SIGINT handled as in an interactive process (Python's default handler) inside the block. A process
    started in the background by a non-interactive shell (``cmd &``) inherits SIGINT ignored, and Python then
    keeps it ignored: a Ctrl-C test would test nothing."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def sigint_default_in_child() -> None:
    """``preexec_fn`` of a child process that receives SIGINT: the default disposition, whatever ours is."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
