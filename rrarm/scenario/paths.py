"""Dotted paths into a scenario's plain data, as written in a sweep file and given to
Scenario.with_overrides: mapping keys joined by dots, list items by [index]: ``controller.K_D``,
``plant.params.m2``, ``events[0].mass``, ``compare.mrac.adaptive.Gamma``.

``apply_overrides(data, {path: value})`` sets each path of a copy of the data: a mapping key that
is not there yet is added (with the mappings on its way), a list item must exist (never added);
OverrideError names the path that cannot be set.  The result is plain data, validated afterwards
as a scenario file is (rrarm.scenario.schema)."""
from __future__ import annotations

import copy
import re

_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


def parse(path: str) -> tuple:
    """('events', 0, 'mass') of 'events[0].mass'; ValueError for anything else."""
    if not isinstance(path, str) or not path:
        raise ValueError(f"{path!r} is not a dotted path")
    out = []
    for piece in path.split("."):
        m = _PART.fullmatch(piece)
        if m is None:
            raise ValueError(f"{path!r} is not a dotted path (keys joined by '.', list items as [0])")
        out.append(m.group(1))
        out += [int(i) for i in _INDEX.findall(m.group(2))]
    return tuple(out)


def text(parts: tuple) -> str:
    """The dotted form of a parsed path."""
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else p)
    return s


def lookup(data, parts: tuple):
    """(True, value) when the path exists in data, else (False, the longest prefix that exists)."""
    node = data
    for k, p in enumerate(parts):
        if isinstance(p, int):
            ok = isinstance(node, list) and p < len(node)
        else:
            ok = isinstance(node, dict) and p in node
        if not ok:
            return False, parts[:k]
        node = node[p]
    return True, node


def assign(data, parts: tuple, value) -> None:
    """data[...][parts[-1]] = value; missing mappings on the way are created (lists are not)."""
    node = data
    for p, nxt in zip(parts[:-1], parts[1:]):
        if isinstance(p, int):
            node = node[p]
        else:
            if node.get(p) is None:
                node[p] = {}
            node = node[p]
    node[parts[-1]] = value


class OverrideError(ValueError):
    """A dotted path that cannot be set in a scenario's data; ``path`` is the path as given."""

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = path, reason


def apply_overrides(data: dict, overrides: dict) -> dict:
    """A deep copy of data with each dotted path set to its value (module docstring)."""
    data = copy.deepcopy(data)
    for key, value in overrides.items():
        try:
            parts = parse(key)
        except ValueError as exc:
            raise OverrideError(key, str(exc)) from None
        found, got = lookup(data, parts[:-1])
        parent, missing = (got, ()) if found else (lookup(data, got)[1], parts[len(got):-1])
        if (any(isinstance(p, int) for p in missing) or not isinstance(parent, (dict, list))
                or (isinstance(parts[-1], int) and not lookup(data, parts)[0])
                or (isinstance(parts[-1], str) and isinstance(parent, list))):
            raise OverrideError(key, "no such field (only mapping keys are added, never list items)")
        assign(data, parts, copy.deepcopy(value))
    return data


def horizon_data(data: dict, t_final: float, kept: list) -> dict | None:
    """The plain data of a scenario (what it was parsed from, which Scenario.with_overrides starts
    from) on the horizon t_final: its events where ``kept`` (one flag per event) and an
    expect.horizon beyond t_final dropped.  None when the data has not one entry per event (the
    caller then dumps the model instead)."""
    data = copy.deepcopy(data)
    events = data.get("events") or []
    if len(events) != len(kept):
        return None
    data["simulation"] = {**(data.get("simulation") or {}), "t_final": t_final}
    data["events"] = [e for e, k in zip(events, kept) if k]
    expect = data.get("expect")
    if isinstance(expect, dict) and isinstance(expect.get("horizon"), (int, float)) and expect["horizon"] > t_final:
        data["expect"] = {k: v for k, v in expect.items() if k != "horizon"}
    return data
