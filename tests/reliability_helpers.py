"""Shared by the reliability tests: one complete result with figures, computed once per session."""
from pathlib import Path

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
