"""Load a drive parameter file (TOML) into `DriveParameters`, checking every value.

A file entry is ``key = { value = ..., unit = "...", label = "...", source = "..." }`` or a plain
``key = value`` (then in the unit the default file uses for that key). A user file overrides
only the keys it names; everything else comes from the default file. Unknown keys, wrong
units, wrong types and out-of-range values are collected and raised together as one
`ParameterError`, one line per problem, each naming the key, the value and what was expected.
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import errno
import functools
import math
import os
import stat
import tomllib
import typing
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import DriveInputError, finite_number
from .schema import DriveParameters
from .units import to_si

DEFAULT_FILE = "default_drive.toml"
PAPER_LIKE_FILE = "paper_like_drive.toml"


class ParameterError(DriveInputError):
    """One or more invalid parameters; ``lines`` holds one message per problem."""

    MAX_LINE = 400  # characters: a key, unit or value of 300 000 characters stays one readable line

    def __init__(self, lines: list[str]):
        self.lines = [x if len(x) <= self.MAX_LINE else x[:self.MAX_LINE - 3] + "..." for x in lines]
        super().__init__("\n".join(self.lines))


def data_file(name: str) -> Path:
    """Path of a data file shipped inside the package (``default_drive.toml``, ...)."""
    return Path(str(resources.files("exudyn_drive.parameters") / "data" / name))


MAX_FILE_BYTES = 1 << 20  # a parameter file is a few kB; anything this large is not one


def _read_toml(path: Path) -> dict:
    """The parsed TOML file; every way a file can be unreadable or not TOML is one `ParameterError` line."""
    name = f"parameter file {str(path)!r}"
    try:
        st = os.stat(path)  # follows symlinks: a loop raises ELOOP here
        if stat.S_ISDIR(st.st_mode):
            raise ParameterError([f"{name}: is a folder, expected a TOML file"])
        if not stat.S_ISREG(st.st_mode):
            raise ParameterError([f"{name}: not a regular file (a device or pipe?), expected a TOML file"])
        if st.st_size > MAX_FILE_BYTES:
            raise ParameterError([f"{name}: {st.st_size} bytes, expected a TOML file below {MAX_FILE_BYTES} bytes"])
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ParameterError([f"{name}: not found"]) from None
    except OSError as e:
        what = "a symbolic link loop" if e.errno == errno.ELOOP else (e.strerror or type(e).__name__)
        raise ParameterError([f"{name}: cannot be read ({what})"]) from None
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ParameterError([f"{name}: UTF-16 text, expected UTF-8 (save the file as UTF-8)"])
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as e:
        raise ParameterError([f"{name}: not UTF-8 text (byte {e.start}: a binary file?), expected a TOML file"]) from None
    if "\x00" in text:
        raise ParameterError([f"{name}: contains NUL characters (a binary file?), expected a TOML file"])
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError([f"{name}: not valid TOML ({e})"]) from None
    except RecursionError:
        raise ParameterError([f"{name}: not valid TOML (nested too deeply)"]) from None
    except ValueError as e:  # e.g. an integer of more than 4300 digits
        raise ParameterError([f"{name}: not valid TOML ({str(e).splitlines()[0][:120]})"]) from None


def read_parameter_file(path: str | Path) -> dict:
    """A parameter file as the nested dict of its TOML (checked to be readable TOML, not yet its keys)."""
    return _read_toml(Path(path))


def _is_entry(node: Any) -> bool:
    return isinstance(node, dict) and "value" in node


def _merge(base: dict, override: dict, prefix: str, errors: list[str]) -> dict:
    """Override ``base`` with ``override``; keys unknown to ``base`` are errors."""
    out = copy.deepcopy(base)
    for key, new in override.items():
        name = f"{prefix}{key}"
        if key not in base:
            near = difflib.get_close_matches(key, list(base), n=1)
            hint = f"; did you mean '{prefix}{near[0]}'?" if near else ""
            shown = name if len(name) <= 80 else name[:77] + "..."
            errors.append(f"key {shown!r}: unknown parameter{hint}")
            continue
        old = base[key]
        if _is_entry(old):
            if isinstance(new, dict):
                unknown = set(new) - {"value", "unit", "label", "source"}
                if unknown or "value" not in new:
                    errors.append(f"key {name!r}: expected a number or a table with 'value' and "
                                  f"optional 'unit', 'label', 'source' (got keys {sorted(map(str, new))})")
                    continue
                not_text = [k for k in ("unit", "label", "source") if k in new and not isinstance(new[k], str)]
                if not_text:
                    k = not_text[0]
                    errors.append(f"key {name!r}: {k} = {_fmt(new[k])}, expected a string "
                                  f"(e.g. {k} = {_fmt(old.get(k, 'user'))})")
                    continue
                entry = {**old, **new}
                if "unit" not in new:
                    entry["unit"] = old["unit"]
                entry.setdefault("label", "user")
                out[key] = entry
            else:
                out[key] = {**old, "value": new, "label": "user", "source": "user file"}
        elif isinstance(old, dict):
            if not isinstance(new, dict):
                errors.append(f"key {name!r}: expected a table of parameters, got {new!r}")
                continue
            out[key] = _merge(old, new, f"{name}.", errors)
        else:
            out[key] = new
    return out


def _fmt(value: Any) -> str:
    """A value as the user would write it, in one line of bounded length: floats in %g form."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**15:
        return f"{'-' if value < 0 else ''}(an integer of about {int(abs(value).bit_length() * 0.30103) + 1} digits)"
    if isinstance(value, list):
        text = "[" + ", ".join(_fmt(v) for v in value[:8]) + (", ..." if len(value) > 8 else "") + "]"
    else:
        text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def _convert(name: str, entry: dict, meta: dict, errors: list[str]) -> Any:
    """Check one entry against its field metadata; return the SI value or None."""
    value, unit = entry["value"], entry.get("unit", "")
    check, si_unit = meta["check"], meta["unit"]
    if not isinstance(unit, str):
        errors.append(f"key {name!r}: unit = {_fmt(unit)}, expected a string such as {si_unit!r}")
        return None
    if check == "bool":
        if not isinstance(value, bool):
            errors.append(f"key {name!r} = {_fmt(value)}: expected true or false")
            return None
        return value
    if check == "string":
        if not isinstance(value, str):
            errors.append(f"key {name!r} = {_fmt(value)}: expected a string")
            return None
        return value
    if check in ("choice", "choice_or_number"):
        if isinstance(value, str):
            if value not in meta["choices"]:
                near = difflib.get_close_matches(value, meta["choices"], n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                errors.append(f"key {name!r} = {_fmt(value)}: expected one of {list(meta['choices'])}{hint}")
                return None
            return value
        if check == "choice_or_number" and finite_number(value):
            si_unit = meta["number_unit"]
            unit = unit or si_unit
            check = "any"
        else:
            errors.append(f"key {name!r} = {_fmt(value)}: expected one of {list(meta['choices'])}")
            return None
    try:
        factor = to_si(1.0, unit, si_unit)
    except ValueError as e:
        shown = (" " + (_fmt(unit) if len(unit) > 20 else unit)) if unit.strip() else ""
        errors.append(f"key {name!r} = {_fmt(value)}{shown}: {e}")
        return None
    if check.startswith("list") or check.startswith("vec3"):
        n = 3 if check.startswith("vec3") else meta.get("length")
        if not isinstance(value, (list, tuple)) or not all(finite_number(x) for x in value):
            errors.append(f"key {name!r} = {_fmt(value)}: expected a list of finite numbers in {si_unit}")
            return None
        if n is not None and len(value) != n:
            errors.append(f"key {name!r}: expected {n} numbers, got {len(value)}")
            return None
        if check.endswith("_positive") and not all(x > 0 for x in value):
            errors.append(f"key {name!r} = {_fmt(value)}: expected every entry > 0 {si_unit}")
            return None
        if check.endswith("_nonnegative") and not all(x >= 0 for x in value):
            errors.append(f"key {name!r} = {_fmt(value)}: expected every entry >= 0 {si_unit}")
            return None
        return tuple(float(x) * factor for x in value)
    if not finite_number(value):
        errors.append(f"key {name!r} = {_fmt(value)}: expected a finite number in {unit or si_unit}")
        return None
    x = float(value) * factor
    if not math.isfinite(x):
        errors.append(f"key {name!r} = {_fmt(value)} {unit}: is beyond the floating-point range in {si_unit}, "
                      "expected a finite value")
        return None
    bad = {
        "positive": (x <= 0, "> 0"),
        "nonnegative": (x < 0, ">= 0"),
        "fraction": (not 0 <= x <= 1, "between 0 and 1"),
        "angle": (abs(x) >= math.pi / 2, "an angle between -90 and 90 deg"),
        "creepage": (not 0 < x < 0.5, "a creepage between 0 and 0.5 (exclusive)"),
        "any": (False, ""),
    }[check]
    if bad[0]:
        errors.append(f"key {name!r} = {_fmt(value)} {unit}: expected {bad[1]}")
        return None
    return x


def _build(cls: type, raw: dict, prefix: str, errors: list[str]) -> Any:
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        if f.name not in raw:
            errors.append(f"key {name!r}: missing")
            continue
        node = raw[f.name]
        sub = hints[f.name]
        if dataclasses.is_dataclass(sub):
            if not isinstance(node, dict) or _is_entry(node):
                errors.append(f"key {name!r}: expected a table [{name}]")
                continue
            kwargs[f.name] = _build(sub, node, f"{name}.", errors)
        elif f.metadata.get("check") == "string" and not _is_entry(node):
            if isinstance(node, str):
                kwargs[f.name] = node
            else:
                errors.append(f"key {name!r} = {_fmt(node)}: expected a string")
        elif not _is_entry(node):
            errors.append(f"key {name!r}: expected {{ value = ..., unit = ... }}, got {node!r}")
        else:
            kwargs[f.name] = _convert(name, node, f.metadata, errors)
    for key in set(raw) - {f.name for f in dataclasses.fields(cls)}:
        errors.append(f"key {prefix}{key!r}: unknown parameter")
    if any(v is None for v in kwargs.values()) or len(kwargs) != len(dataclasses.fields(cls)):
        return None
    return cls(**kwargs)


def load_parameters(path: str | Path | None = None, overrides: dict | None = None) -> DriveParameters:
    """Load the default data set, overridden by the file ``path`` and the dict ``overrides``.

    ``overrides`` has the same nested form as a file, e.g. ``{"gear": {"k_G": 2e9}}``.
    Raises `ParameterError` listing every problem, one line each.
    """
    from .checks import check_consistency, check_plausibility  # local import: checks needs the schema only

    if path is not None and not isinstance(path, (str, Path)):
        raise ParameterError([f"parameter file {_fmt(path)}: expected a path (str or pathlib.Path) or None"])
    if overrides is not None and not (isinstance(overrides, dict) and all(isinstance(k, str) for k in overrides)):
        raise ParameterError([f"overrides = {_fmt(overrides)}: expected a dict of sections, e.g. "
                              "{'gear': {'k_G': 2e9}}"])
    errors: list[str] = []
    raw = _read_toml(data_file(DEFAULT_FILE))
    if path is not None:
        raw = _merge(raw, _read_toml(Path(path)), "", errors)
    if overrides:
        raw = _merge(raw, overrides, "", errors)
    params = _build(DriveParameters, raw, "", errors)
    if errors:
        raise ParameterError(errors)
    # implausible values alone: the consistency checks' messages would only derive from them
    errors = check_plausibility(params, _default_parameters()) if path is not None or overrides else []
    errors = errors or check_consistency(params)
    if errors:
        raise ParameterError(errors)
    return params



@functools.lru_cache(maxsize=1)
def _default_parameters() -> DriveParameters:
    errors: list[str] = []
    params = _build(DriveParameters, _read_toml(data_file(DEFAULT_FILE)), "", errors)
    if errors:
        raise ParameterError(errors)
    return params


def parameter_table(path: str | Path | None = None) -> list[dict]:
    """Every entry of the (merged) data set as rows: key, value, unit, label, source."""
    errors: list[str] = []
    raw = _read_toml(data_file(DEFAULT_FILE))
    if path is not None:
        raw = _merge(raw, _read_toml(Path(path)), "", errors)
    if errors:
        raise ParameterError(errors)
    rows: list[dict] = []

    def walk(node: dict, prefix: str) -> None:
        for key, sub in node.items():
            if _is_entry(sub):
                rows.append({"key": prefix + key, **{k: sub.get(k, "") for k in ("value", "unit", "label", "source")}})
            elif isinstance(sub, dict):
                walk(sub, f"{prefix}{key}.")

    walk(raw, "")
    return rows
