"""One robot, description to generated folder: derive, build the Functions, write them."""
from __future__ import annotations

from pathlib import Path

from .emit import write_generated
from .pipeline import derive_robot

# The Lyapunov certificates (derive/certificates/) are proved on the RR derivation; the robot
# that carries them in its folder.
CERTIFIED_ROBOT = "rr"


def write_robot(description, description_bytes: bytes, out: Path, command: str = "make derive") -> int:
    """Derive ``description`` and write its folder ``out``; returns the number of functions."""
    from .spatial.model import SpatialRobot
    if isinstance(description, SpatialRobot):
        from .spatial.pipeline import SpatialDerivation
        der = SpatialDerivation(description)
        funcs = der.functions()
        extra = der.manifest_extra(funcs)
    else:
        der = derive_robot(description)
        funcs = der.functions()
        extra = der.manifest_extra()
    out.mkdir(parents=True, exist_ok=True)
    name = "description.urdf" if getattr(description, "source", "") == "urdf" else "description.yaml"
    (out / name).write_bytes(description_bytes)
    write_generated(funcs, out, extra, description.name, der.prefix, description_bytes,
                    certificates=description.name == CERTIFIED_ROBOT, command=command)
    return len(funcs)
