"""The identified robot as a description rrarm-derive takes (docs/identification.md "Outputs"):
the robot's own description (the copy in its generated folder) with each link's mass, centre of
mass, inertia and joint friction replaced by the consistent estimate, renamed <name>_identified
(two robots of one name cannot share a process: each has its own native module).

- planar YAML (`links:`): mass, com (lc_i), inertia (about the centre of mass), friction;
- DH table (`dh:`): mass, com (3, frame i), inertia (3 x 3 about the centre of mass, axes of frame i),
  friction;
- URDF: each chain link's <inertial> (origin at the centre of mass, the tensor about it in the link's
  axes) on the link whose frame is L_i -- the joint's child, the tip link for the last body -- and
  removed from the links merged into it (rrarm.identify.urdf.fixed_subtree), so the derivation's
  merge gives the estimate back; <dynamics damping> of each chain joint.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import yaml

from rrarm.identify.urdf import chain, description_urdf, fixed_subtree, tip_of

SUFFIX = "_identified"
_TENSOR = ("xx", "xy", "xz", "yy", "yz", "zz")


def identified_name(name: str) -> str:
    return (name[:32 - len(SUFFIX)] + SUFFIX).lower()


def file_name(robot) -> str:
    return "identified.urdf" if description_urdf(robot) is not None else "identified.yaml"


def description_text(robot, params: dict) -> str:
    """The identified description (YAML or URDF text)."""
    if description_urdf(robot) is not None:
        return _urdf(robot, params)
    source = Path(robot.folder) / "description.yaml"
    data = yaml.safe_load(source.read_text())
    data["name"] = identified_name(data["name"])
    data["title"] = f"{data.get('title', robot.name)} (identified: rrarm-identify)"
    n = robot.n
    if "dh" in data:
        for i, row in enumerate(data["dh"][:n], start=1):
            row["mass"] = params[f"m{i}"]
            row["com"] = [params[f"c{a}{i}"] for a in "xyz"]
            I = {k: params[f"I{k}{i}"] for k in _TENSOR}
            row["inertia"] = [[I["xx"], I["xy"], I["xz"]], [I["xy"], I["yy"], I["yz"]], [I["xz"], I["yz"], I["zz"]]]
            row["friction"] = params[f"d{i}"]
    else:
        for i, link in enumerate(data["links"][:n], start=1):
            link.update({"mass": params[f"m{i}"], "com": params[f"lc{i}"], "inertia": params[f"I{i}"],
                         "friction": params[f"d{i}"]})
    for i, entry in enumerate(data.get("joints") or [], start=1):      # the declared joint terms
        for key, name in (("coulomb", "Fc"), ("offset", "offset"), ("armature", "Im")):
            if f"{name}{i}" in params and entry is not None:
                entry[key] = params[f"{name}{i}"]
    header = (f"# {robot.name} with the physically consistent estimate of rrarm-identify; "
              "derive it with rrarm-derive.\n")
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120)


def _urdf(robot, params: dict) -> str:
    tree = ET.parse(description_urdf(robot))
    root = tree.getroot()
    root.set("name", identified_name(root.get("name") or robot.name))
    tip = tip_of(robot)
    movable, _ = chain(root, tip)
    links = {link.get("name"): link for link in root.iter("link")}
    joints = {j.get("name"): j for j in root.iter("joint")}
    for i, joint in enumerate(movable, start=1):
        merged = fixed_subtree(root, joint.child)
        body = tip if i == len(movable) and tip in merged else joint.child
        for name in merged:
            for el in links[name].findall("inertial"):
                links[name].remove(el)
        inertial = ET.SubElement(links[body], "inertial")
        ET.SubElement(inertial, "origin", {"xyz": " ".join(repr(params[f"c{a}{i}"]) for a in "xyz"), "rpy": "0 0 0"})
        ET.SubElement(inertial, "mass", {"value": repr(params[f"m{i}"])})
        ET.SubElement(inertial, "inertia", {f"i{k}": repr(params[f"I{k}{i}"]) for k in _TENSOR})
        element = joints[joint.name]
        dyn = element.find("dynamics")
        if dyn is None:
            dyn = ET.SubElement(element, "dynamics")
        dyn.set("damping", repr(params[f"d{i}"]))
    ET.indent(tree)
    return ("<?xml version=\"1.0\"?>\n<!-- " + f"{robot.name} with the physically consistent estimate of "
            f"rrarm-identify; derive it with rrarm-derive, the chain's tip link {tip} -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")
