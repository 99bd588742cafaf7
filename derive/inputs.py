"""What every description reader (planar YAML, DH table, URDF and its options) shares: the one-line
error, the joint limit, strict numbers, robot names, and reading a file with a bound.

- DescriptionError: 'FILE: field: reason', one line; rrarm-derive prints it and exits 2.
- MAX_JOINTS: the moving joints of any robot, planar or spatial, from any kind of file; checked
  as soon as the joints are known, before any derivation (docs/robots.md, "Limits": derive time,
  C size and compile time per number of joints, bench/derive_limits.py).
- Files are read by rrfiles.yaml12 (the reader of the scenario files): regular files only, at most
  rrfiles.yaml12.MAX_FILE_BYTES, UTF-8; YAML numbers as YAML 1.2 reads them (`1e-3` is a number).
"""
from __future__ import annotations

import math
import re
import unicodedata
from pathlib import Path

MAX_JOINTS = 8
# Every number of a description is in SI units (m, kg, kg m^2, rad, N m s/rad, m/s^2): one beyond
# 1e6 in magnitude is a typo, and its squares and products would overflow the derivation.
MAX_MAGNITUDE = 1e6


class DescriptionError(ValueError):
    """A robot description that cannot be used; the message is one line 'FILE: field: reason'."""


def fail(source, field: str, reason: str):
    raise DescriptionError(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")


def check_joint_count(n: int, source, field: str, hint: str = "") -> None:
    if n > MAX_JOINTS:
        fail(source, field, f"{n} moving joints, more than rrarm-derive's limit of {MAX_JOINTS} "
                            f"(derive.inputs.MAX_JOINTS; docs/robots.md, Limits){hint}")


def shown(value, width: int = 60) -> str:
    """repr(value), cut to ``width`` characters: an error stays one readable line."""
    text = repr(value)
    return text if len(text) <= width else text[:width - 3] + "..."


def number(value) -> float:
    """A finite number: YAML strings and booleans are not silently coerced into masses."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number, got {type(value).__name__} {shown(value)}")
    try:
        value = float(value)
    except OverflowError:                     # an integer of hundreds of digits
        raise ValueError("must be a finite number, got an integer too large for a float") from None
    if not math.isfinite(value):
        raise ValueError(f"must be finite, got {value}")
    if abs(value) > MAX_MAGNITUDE:
        raise ValueError(f"must be at most {MAX_MAGNITUDE:g} in magnitude (SI units; derive.inputs.MAX_MAGNITUDE), "
                         f"got {value:g}")
    return value


def number_problem(values) -> str | None:
    """Why numbers read from a file (a URDF's) cannot be used: not finite, or beyond MAX_MAGNITUDE."""
    import numpy as np
    values = np.asarray(values, float)
    if not np.all(np.isfinite(values)):
        return f"must be finite numbers, got {shown(values.tolist())}"
    if np.abs(values).max(initial=0.0) > MAX_MAGNITUDE:
        return f"must be at most {MAX_MAGNITUDE:g} in magnitude (SI units; derive.inputs.MAX_MAGNITUDE)"
    return None


def location(loc) -> str:
    """A pydantic error location as the dotted field name of the file ('dh.2.inertia')."""
    return ".".join(str(p) for p in loc if not (isinstance(p, str) and p.startswith("function-")))


def validation_error(exc, source) -> DescriptionError:
    """The first error of a pydantic ValidationError as one line naming the field."""
    err = exc.errors()[0]
    msg = err["msg"].removeprefix("Value error, ")
    where = location(err["loc"])
    return DescriptionError(f"{source}: {where}: {msg}" if where else f"{source}: {msg}")


# A robot name names the generated folder, the C symbols (rrarm_<name>_H) and a Python module:
# lower-case letters and digits in words joined by single underscores (CasADi refuses '__' and a
# leading '_' in a Function name; the prefix rrarm_<name>_ must not end in '__').
NAME_PATTERN = r"^[a-z][a-z0-9]*(?:_[a-z0-9]+)*$"
MAX_NAME = 32


def valid_name(name: str) -> bool:
    return len(name) <= MAX_NAME and re.fullmatch(NAME_PATTERN, name) is not None


def robot_name(value) -> str:
    """The `name:` of a YAML description: refused unless it is already a valid robot name (it is
    what Robot.load and the folder are called, so it is not changed behind the user's back)."""
    if not isinstance(value, str):
        raise ValueError(f"must be a text, got {type(value).__name__} {shown(value)}")
    if not valid_name(value):
        raise ValueError(f"must be lower-case letters and digits, words joined by single '_' (a C "
                         f"identifier of at most {MAX_NAME} characters, such as {identifier(value)!r}), got {shown(value)}")
    return value


def identifier(name: str) -> str:
    """A valid robot name made from any text (a URDF's <robot name>): accents dropped, every run of
    other characters one '_', no '_' at either end, 'r_' before a leading digit, at most MAX_NAME
    characters; 'robot' when nothing is left.  `Arm (v2)` -> arm_v2, `../../x` -> x."""
    ascii_text = unicodedata.normalize("NFKD", name or "").encode("ascii", "ignore").decode()
    words = re.findall(r"[a-z0-9]+", ascii_text.lower())
    out = "_".join(words) or "robot"
    if not out[0].isalpha():
        out = f"r_{out}"
    return out[:MAX_NAME].rstrip("_")


def read_text(path: Path, what: str) -> str:
    """The file's text, read as rrfiles.yaml12.read_text reads a scenario (regular file, size
    bound, UTF-8); DescriptionError naming the file otherwise."""
    from rrfiles.yaml12 import YAMLRefused, read_text as bounded
    try:
        return bounded(path, what)
    except YAMLRefused as exc:
        raise DescriptionError(f"{path}: {exc}") from None


def read_yaml(path: Path) -> dict:
    """A description file's mapping (rrfiles.yaml12: YAML 1.2 numbers, duplicate keys and sizes
    refused); DescriptionError with the dotted field of a refused value."""
    from rrfiles.yaml12 import YAMLRefused, load_mapping
    try:
        return load_mapping(path, "robot description")
    except YAMLRefused as exc:
        raise DescriptionError(f"{path}: {exc}") from None
    except RecursionError:
        raise DescriptionError(f"{path}: nested too deeply") from None
