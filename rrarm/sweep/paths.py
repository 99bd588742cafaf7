"""Dotted paths into a scenario's plain data, as written in a sweep file: mapping keys joined by
dots, list items by [index]: ``controller.K_D``, ``plant.params.m2``, ``events[0].mass``,
``compare.mrac.adaptive.Gamma``."""
from __future__ import annotations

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
