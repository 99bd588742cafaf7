"""Controllers of the paper, each a pure law on CasADi expressions (see base.Controller), with its
scenario spec and its entry in rrarm.control.registry.  The import order below is the order of the
scenario's union of controller types (pd, computed_torque, adaptive, mrac, pid, hybrid, opspace, force)."""
from rrarm.control.base import Controller, gain_matrix
from rrarm.control.pd import PD
from rrarm.control.computed_torque import ComputedTorque
from rrarm.control.adaptive import SlotineLi
from rrarm.control.mrac import MRACSpec
from rrarm.control.linear_mrac import LinearMRAC
from rrarm.control.model_reference import ModelReference, ReferenceModel, Sum
from rrarm.control.pid import PID, TABLE_II, PIDBlock
from rrarm.control.hybrid import HybridSpec
from rrarm.control.opspace import OperationalSpace, SingularityDamping
from rrarm.control.force import ForceControl
from rrarm.control.registry import CONTROLLERS, Certificate, ControllerEntry, register_controller

__all__ = ["Controller", "gain_matrix", "PD", "ComputedTorque", "SlotineLi", "PID", "PIDBlock",
           "TABLE_II", "LinearMRAC", "ModelReference", "ReferenceModel", "Sum", "OperationalSpace",
           "SingularityDamping", "ForceControl", "MRACSpec", "HybridSpec", "CONTROLLERS", "Certificate",
           "ControllerEntry", "register_controller"]
