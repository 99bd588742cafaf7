"""MRAC (paper VI.C): the reference model W_m per joint (rrarm.control.model_reference) around the
Slotine-Li law on an arm plant or the state-feedback law of eq. 25 on the linear plant; its
scenario spec and registry entry."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from rrarm.model.spec_robot import default_robot
from rrarm.control.adaptive import EVENT_NOTE, AdaptiveLawSpec, SlotineLi
from rrarm.control.linear_mrac import LinearLawSpec, LinearMRAC
from rrarm.control.model_reference import ModelReference, ModelReferenceSpec, certified_model_reference
from rrarm.control.registry import Certificate, ControllerEntry, register_controller


class MRACSpec(ModelReferenceSpec):
    type: Literal["mrac"]
    adaptive: AdaptiveLawSpec = Field(default_factory=AdaptiveLawSpec, description="law on an arm plant")
    linear: LinearLawSpec = Field(default_factory=LinearLawSpec, description="law on plant linear")

    def law(self, plant, robot=None):
        """The Slotine-Li law on a robot plant, the state-feedback law of eq. 25 on another (linear)."""
        robot = robot or default_robot()
        if not plant.robot:
            return self.linear.build(self.reference_model, robot.n)
        return self.adaptive.build(robot)

    def build(self, plant, robot=None):
        return self.wrap(self.law(plant, robot))


def check_law_for_plant(spec, scenario, label: str) -> None:
    """`adaptive:` is the law on a robot plant, `linear:` the law on the linear plant."""
    plant = scenario.plant_entry
    if not plant.robot and "adaptive" in spec.model_fields_set:
        raise ValueError(f"{label}.adaptive: is the law for a robot plant (arm); plant {plant.name} takes 'linear'")
    if plant.robot and "linear" in spec.model_fields_set:
        raise ValueError(f"{label}.linear: is the law for plant linear; plant {plant.name} takes 'adaptive'")


def certificate(c, plant) -> Certificate:
    if isinstance(c, LinearMRAC):
        return Certificate("linear_mrac")
    if isinstance(c, SlotineLi):
        return Certificate("adaptive_joint_space" if c.friction else "adaptive_joint_space_no_friction",
                           event_notes=(EVENT_NOTE,))
    return Certificate(title=f"mrac around a {type(c).__name__}")


register_controller(ControllerEntry("mrac", ModelReference, MRACSpec, space="joint", consumes=("r",),
                                    plant_spaces=("joint",), needs_robot=False, certificate=certificate,
                                    certified_law=certified_model_reference, exportable=True,
                                    check=check_law_for_plant, examples=lambda n, plant: [{}],
                                    comparison_role="mrac"))
