"""The hybrid PID + MRAC controller (paper VII.B, Fig. 8): the MRAC law and the PID of Table II in
parallel (rrarm.control.model_reference.Sum) inside one reference model W_m; its scenario spec and
registry entry (certificates hybrid_adaptive_pid / hybrid_linear_mrac_pid plus the hyperstability
conditions of paper VII.A)."""
from __future__ import annotations

from typing import Literal

from rrarm.control.linear_mrac import LinearMRAC
from rrarm.control.model_reference import ModelReference, Sum, certified_model_reference
from rrarm.control.mrac import MRACSpec, check_law_for_plant
from rrarm.control.pid import PID, PIDGains, examples
from rrarm.control.registry import Certificate, ControllerEntry, register_controller


class HybridSpec(PIDGains, MRACSpec):
    type: Literal["hybrid"]

    def build(self, plant, robot=None):
        return self.wrap(Sum((self.law(plant, robot), self.pid(robot))))


def certificate(c: Sum, plant) -> Certificate:
    law = next((p for p in c.parts if not isinstance(p, PID)), None)
    return Certificate("hybrid_linear_mrac_pid" if isinstance(law, LinearMRAC) else "hybrid_adaptive_pid", law=law)


register_controller(ControllerEntry("hybrid", ModelReference, HybridSpec, space="joint", consumes=("r",),
                                    plant_spaces=("joint",), needs_robot=False, certificate=certificate,
                                    certified_law=certified_model_reference, exportable=True,
                                    check=check_law_for_plant, examples=examples, comparison_role="hybrid"))
