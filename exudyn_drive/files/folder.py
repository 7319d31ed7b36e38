"""Accepting an output folder: create it, or take an existing one with overwrite; clean dead runs' leftovers."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .atomic import OutputError, reason
from .manifest import restore_previous
from .names import clean_dead_leftovers, is_own_name, own_prefix


def check_folder_name(out_dir: str | Path) -> Path:
    """``out_dir`` as a Path; an empty name is refused (it would silently mean the current folder)."""
    if not isinstance(out_dir, (str, os.PathLike)):
        raise OutputError(f"output folder {out_dir!r}: expected a folder name (str or pathlib.Path)")
    if isinstance(out_dir, str) and not out_dir.strip():
        raise OutputError(f"output folder {out_dir!r}: expected a folder name ('.' for the current folder)")
    return Path(out_dir)



def check_output_file(path: str | Path, option: str) -> Path:
    """A file the command will write at its end (``option`` names it), checked before any work: not a
    folder, and in a folder that exists and can be written (refused as an `OutputError` naming ``option``)."""
    p = Path(path)
    if isinstance(path, str) and not path.strip():
        raise OutputError(f"option {option} '': expected a file name")
    if p.is_dir():
        raise OutputError(f"option {option} {str(p)!r}: is a folder, expected a file name")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"option {option} {str(p)!r}: the folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"option {option} {str(p)!r}: the folder {str(parent)!r} cannot be written")
    return p

def user_entries(folder: Path) -> list[str]:
    """The names in ``folder`` that are not the package's own lock or temporaries."""
    return [e.name for e in os.scandir(folder) if not is_own_name(e.name)]


def prepare_output_dir(out_dir: str | Path, overwrite: bool) -> Path:
    """Create out_dir, or accept an existing one with ``overwrite``; fail with a clear message.

    Leftovers of dead runs of this machine (`names.clean_dead_leftovers`) are removed; a previous
    result that a killed run had moved aside is put back first (`manifest.restore_previous`).
    Nothing else in the folder is touched here.
    """
    out = check_folder_name(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError(f"output folder {str(out)!r}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        clean_dead_leftovers(out, restore=restore_previous)
        if not overwrite and user_entries(out):
            raise OutputError(f"output folder {str(out)!r}: exists and is not empty; pass --overwrite to replace "
                              "its files")
        probe = tempfile.NamedTemporaryFile(dir=out, prefix=own_prefix("tmp"), suffix="-write-test", delete=True)
        probe.close()
    except OutputError:
        raise
    except OSError as e:
        raise OutputError(f"output folder {str(out)!r}: not writable ({reason(e)})") from None
    return out
