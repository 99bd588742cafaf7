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
    extra_files = dict(getattr(description, "extra_files", ()))
    # The description as given (a URDF, or a YAML file), and what it names (the URDF beside an options file).
    bare_urdf = getattr(description, "source", "") == "urdf" and "description.urdf" not in extra_files
    (out / ("description.urdf" if bare_urdf else "description.yaml")).write_bytes(description_bytes)
    for name, data in extra_files.items():
        (out / name).write_bytes(data)
    write_generated(funcs, out, extra, description.name, der.prefix, description_bytes,
                    certificates=description.name == CERTIFIED_ROBOT, command=command)
    return len(funcs)
