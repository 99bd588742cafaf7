"""The `type:` tags of a scenario's tagged unions, which pydantic puts into a validation error's
location: rrarm.model.spec_types.one_line drops them, so that an error names the field path of the
file (`controller.K_D`, not `controller.adaptive.K_D`)."""
from __future__ import annotations

from rrarm.control.registry import controllers
from rrarm.sim.registry import plants, references


def tags() -> set:
    """Every registered controller, plant and reference, the nested ones, and the payload event."""
    out = {"payload"}
    out.update(controllers())
    for e in plants().values():
        out.update(e.types)
    for e in references().values():
        out.add(e.name)
        out.update(e.tags)
    return out
