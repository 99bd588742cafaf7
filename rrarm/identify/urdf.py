"""The chain of a robot derived from a URDF (its generated folder keeps the file as
description.urdf), read with the standard library's XML parser: the movable joints from the root to
the tip in order (their limits), and the links whose inertia the derivation merged into each
link's body -- the same walk as derive/spatial/urdf.py, which the runtime may not import:

- revolute, continuous and prismatic joints are movable; fixed joints merge their child into the
  parent's body (every link reachable from a movable joint's child through fixed joints);
- the last body is expressed in the tip link's frame (the manifest's title names the tip:
  "... tip LINK)").
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class ChainJoint:
    name: str
    type: str
    child: str
    lower: float            # -inf when the file gives none (continuous)
    upper: float
    velocity: float         # inf when the file gives none


def description_urdf(robot) -> Path | None:
    path = Path(robot.folder) / "description.urdf"
    return path if path.is_file() else None


def tip_of(robot) -> str | None:
    m = re.search(r"tip ([^)]+)\)\s*$", robot.manifest.get("title", ""))
    return m.group(1) if m else None


def _float(value, default: float) -> float:
    try:
        return float(value) if value is not None else default
    except ValueError:
        return default


def chain(root: ET.Element, tip: str) -> tuple[list[ChainJoint], list[ET.Element]]:
    """(the movable joints root -> tip, every joint on that path) of a parsed URDF."""
    parent_joint = {j.find("child").get("link"): j for j in root.iter("joint") if j.find("child") is not None}
    path, link = [], tip
    while link in parent_joint:
        j = parent_joint[link]
        path.append(j)
        link = j.find("parent").get("link")
        if len(path) > len(parent_joint):
            raise ValueError("the joints form a loop")
    path.reverse()
    movable = []
    for j in path:
        kind = j.get("type")
        if kind not in MOVABLE:
            continue
        limit = j.find("limit")
        get = (lambda key, default: _float(limit.get(key), default) if limit is not None else default)
        lo, hi = (-math.inf, math.inf) if kind == "continuous" else (get("lower", -math.inf), get("upper", math.inf))
        movable.append(ChainJoint(j.get("name"), kind, j.find("child").get("link"), lo, hi, get("velocity", math.inf)))
    return movable, path


def fixed_subtree(root: ET.Element, link: str) -> list[str]:
    """link and every link reached from it through fixed joints only."""
    children: dict[str, list] = {}
    for j in root.iter("joint"):
        if j.get("type") == "fixed":
            children.setdefault(j.find("parent").get("link"), []).append(j.find("child").get("link"))
    out, stack = [], [link]
    while stack:
        current = stack.pop()
        out.append(current)
        stack += children.get(current, [])
    return out


def joint_limits(robot) -> list[ChainJoint] | None:
    """The chain's joints with their URDF limits, or None for a robot not derived from a URDF."""
    path, tip = description_urdf(robot), tip_of(robot)
    if path is None or tip is None:
        return None
    joints, _ = chain(ET.parse(path).getroot(), tip)
    return joints if len(joints) == robot.n else None
