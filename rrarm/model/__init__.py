"""The model layer: a robot over its generated folder (robot references, manifest, native binding,
compile cache), the paper's RR arm, physical consistency of its parameters, the generated Functions
as CasADi building blocks, base parameters and workspace checks.  Imports nothing above it."""
from rrarm.model.arm import ArmParameters, RRArm
from rrarm.model.generated import GeneratedCodeError
from rrarm.model.physical import PhysicalParameterError
from rrarm.model.robot import Robot
from rrarm.model.robot_functions import MissingFunctionError

__all__ = ["ArmParameters", "GeneratedCodeError", "MissingFunctionError", "PhysicalParameterError", "RRArm", "Robot"]
