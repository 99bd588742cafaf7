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
    extra_files = dict(getattr(description, "extra_files", ()))
    # The description as given (a URDF, or a YAML file), and what it names (the URDF beside an options file).
    bare_urdf = reader_of(description) == "urdf" and "description.urdf" not in extra_files
    (out / ("description.urdf" if bare_urdf else "description.yaml")).write_bytes(description_bytes)
    for name, data in extra_files.items():
        (out / name).write_bytes(data)
    write_generated(funcs, out, extra, description.name, der.prefix, description_bytes,
                    sources=robot_sources(pipeline, reader_of(description), certificates),
                    certificates=certificates, command=command)
    return len(funcs)
