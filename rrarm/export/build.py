"""An export from a scenario: which controller, at which period, with which torque limit
(docs/sampled.md, "Exporting the controller"), refused in one line when the registry's entry says
the law cannot be exported.

    plan = plan_of(scenario, label="controller", with_reference=True)
"""
from __future__ import annotations

from rrarm.control.registry import controllers
from rrarm.export.plan import ExportError, ExportPlan
from rrarm.sim.sampling import Sampling


def plan_of(scenario, label: str | None = None, with_reference: bool = True) -> ExportPlan:
    """The ExportPlan of the scenario's controller (of `compare.<label>` in a compare scenario): the
    step at simulation.control's rate and saturation, or at dt with simulation.tau_max without it."""
    specs = scenario.controllers_spec()
    if scenario.compare is not None and label is None:
        raise ExportError(f"compare: the scenario compares {', '.join(specs)}; name one with --controller")
    key = "controller" if scenario.compare is None else label
    if key not in specs:
        where = "--controller" if scenario.compare is not None else "controller"
        raise ExportError(f"{where}: no controller {label!r} in the scenario (it has {', '.join(specs)})")
    spec = specs[key]
    where = "controller" if scenario.compare is None else f"compare.{key}"
    entry = controllers()[spec.type]
    if not entry.exportable:
        raise ExportError(f"{where}.type: {spec.type} cannot be exported: {entry.export_note}")
    plant = scenario.build_plant()
    sim = scenario.simulation
    if sim.control is not None:
        sampling = sim.control.build(plant)
    else:
        sampling = Sampling(1.0 / sim.dt, saturation=sim.tau_max).sized(plant.n)
    controller = spec.build(scenario.plant_entry, scenario.robot_model)
    return ExportPlan(plant, controller, scenario.build_reference(), sampling, with_reference)
