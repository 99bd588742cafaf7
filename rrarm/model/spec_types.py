"""Field types of the scenario specs, and the one line a failed validation is reported in.

pydantic's lax mode coerces the string "100" and the boolean true to the numbers 100.0 and 1.0,
and 1 or "yes" to the flag true: a quoted number or a misplaced flag in a scenario file would run
silently.  Number, Flag and Elbow take only what they say (ints stay numbers: ``K_D: 100``).
"""
from __future__ import annotations

import numbers
import re
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import BeforeValidator, ValidationError


def _kind(v) -> str:
    """What a value is, in the words of a YAML file."""
    if isinstance(v, str):
        return f"the string {v!r}"
    if isinstance(v, (bool, np.bool_)):
        return f"the boolean {str(bool(v)).lower()}"
    if v is None:
        return "null (no value)"
    if isinstance(v, (list, tuple)):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, numbers.Number):
        return f"the number {v}"
    return f"a {type(v).__name__}"


def _number(v) -> float:
    # numbers.Real: int, float and numpy's numbers, but not bool (nor numpy's bool_, not a Real).
    if isinstance(v, numbers.Real) and not isinstance(v, bool):
        try:
            return float(v)
        except OverflowError:
            raise ValueError(f"must be a number of float64 size, got an integer of {len(str(abs(v)))} digits") from None
    raise ValueError(f"must be a number, got {_kind(v)}")


def _flag(v) -> bool:
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    raise ValueError(f"must be true or false, got {_kind(v)}")


def _elbow(v):
    if isinstance(v, numbers.Real) and not isinstance(v, bool) and v in (1, -1):
        return int(v)
    raise ValueError(f"must be 1 or -1, got {_kind(v)}")


Number = Annotated[float, BeforeValidator(_number)]   # finiteness: the specs' allow_inf_nan=False
Flag = Annotated[bool, BeforeValidator(_flag)]
Elbow = Annotated[Literal[1, -1], BeforeValidator(_elbow)]
Pair = tuple[Number, Number]
Gain = Union[Number, list[Number], list[list[Number]]]      # scalar (x I), diagonal, or matrix


# -- the one line of a ValidationError ------------------------------------------------------------------
# The loc entry pydantic inserts for the member of a Union being tried: 'function-before[_number(),
# float]', 'list[...]', "literal['zeros']", 'tuple[...]', or a plain type name.
_MEMBER = re.compile(r"^(?:[a-z-]+\[.*\]|float|int|str|bool|none)$")


def _is_member(part) -> bool:
    return isinstance(part, str) and bool(_MEMBER.match(part))


def most_relevant(errors: list[dict]) -> dict:
    """The error to report.  pydantic lists an error per member of a failing Union (for
    theta_hat0: [1, nan] both "Input should be 'zeros'" and, under list[...], "Input should be a
    finite number"): report the member that got deepest into the value, i.e. the one whose outer
    type matched; the first member on a tie.  Otherwise the first error."""
    first = errors[0]
    if first["type"] == "extra_forbidden":
        return first
    loc = first["loc"]
    i = next((k for k, p in enumerate(loc) if _is_member(p)), None)
    if i is None:
        return first
    same = [e for e in errors if e["loc"][:i] == loc[:i] and len(e["loc"]) > i and _is_member(e["loc"][i])]
    return max(same, key=lambda e: len(e["loc"]))     # max keeps the first of equals


def message(err: dict) -> str:
    if err["type"] == "finite_number":
        return f"must be a finite number, got {err['input']}"
    return err["msg"].removeprefix("Value error, ")


def location(err: dict, tags: set) -> str:
    """The field path of an error, as written in the file: pydantic puts the tag of a
    discriminated union (controller.adaptive.K_D) and the member of a plain Union into the path;
    drop both (but not the offending key of an unknown-key error, whatever it is called)."""
    loc = err["loc"]
    keep_last = err["type"] == "extra_forbidden"
    parts = []
    for i, p in enumerate(loc):
        if not (keep_last and i == len(loc) - 1):
            prev = loc[i - 1] if i > 0 else None
            prev2 = loc[i - 2] if i > 1 else None
            if p in tags and (prev in ("plant", "reference", "controller") or prev2 in ("compare", "events", "segments")):
                continue
            if _is_member(p) or p == "[key]":     # '[key]': the key of a dict entry failed
                continue
        parts.append(str(p))
    return ".".join(parts)


def one_line(exc: ValidationError, tags: set) -> tuple[str, str]:
    """(field path, reason) of the error to report."""
    err = most_relevant(exc.errors())
    return location(err, tags), message(err)


# -- the base of every spec, and the shapes a robot fixes -------------------------------------------------
from pydantic import BaseModel, ConfigDict  # noqa: E402

Vector = list[Number]                                        # one entry per joint (length checked against the robot)


class Spec(BaseModel):
    # NaN and +-inf are bad input everywhere in a scenario; unknown keys are errors.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, defer_build=True)
