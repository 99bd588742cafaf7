"""One robot, description to generated folder: derive, build the Functions, write them."""
from __future__ import annotations

from pathlib import Path

from .emit import write_generated
from .sources import robot_sources

# The Lyapunov certificates (derive/certificates/) are proved on the RR derivation; the robot
# that carries them in its folder.
CERTIFIED_ROBOT = "rr"


def reader_of(description) -> str:
    """Which reader made the description: 'planar' (description.py), 'dh' or 'urdf' (derive/spatial/)."""
    source = getattr(description, "source", "")
    return "urdf" if source == "urdf" else "dh" if source.startswith("dh") else "planar"


def write_robot(description, description_bytes: bytes, out: Path, command: str = "make derive") -> int:
    """Derive ``description`` and write its folder ``out``; returns the number of functions."""
    from .spatial.model import SpatialRobot
    if isinstance(description, SpatialRobot):
        from .spatial.pipeline import SpatialDerivation
        der = SpatialDerivation(description)
        funcs = der.functions()
        extra = der.manifest_extra(funcs)
        pipeline = "spatial"
    else:
        from .pipeline import derive_robot
        der = derive_robot(description)
        funcs = der.functions()
        extra = der.manifest_extra()
        pipeline = "planar"
    certificates = description.name == CERTIFIED_ROBOT
    out.mkdir(parents=True, exist_ok=True)
    name = "description.urdf" if reader_of(description) == "urdf" else "description.yaml"
    (out / name).write_bytes(description_bytes)
    write_generated(funcs, out, extra, description.name, der.prefix, description_bytes,
                    sources=robot_sources(pipeline, reader_of(description), certificates),
                    certificates=certificates, command=command)
    return len(funcs)
