"""Controllers of the paper, each a pure law on CasADi expressions (see base.Controller)."""
from rrarm.control.adaptive import SlotineLi
from rrarm.control.base import REGISTRY, Controller, gain_matrix
from rrarm.control.computed_torque import ComputedTorque
from rrarm.control.force import ForceControl
from rrarm.control.linear_mrac import LinearMRAC
from rrarm.control.model_reference import ModelReference, ReferenceModel, Sum
from rrarm.control.opspace import OperationalSpace, SingularityDamping
from rrarm.control.pd import PD
from rrarm.control.pid import PID, TABLE_II, PIDBlock

__all__ = ["Controller", "REGISTRY", "gain_matrix", "PD", "ComputedTorque", "SlotineLi", "PID", "PIDBlock",
           "TABLE_II", "LinearMRAC", "ModelReference", "ReferenceModel", "Sum", "OperationalSpace",
           "SingularityDamping", "ForceControl"]
