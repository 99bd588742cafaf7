"""The model layer: a robot over its generated folder (manifest, native binding, compile cache),
the paper's RR arm, the generated Functions as CasADi building blocks, base parameters and
workspace checks.  Imports nothing above it."""
from rrarm.model.arm import ArmParameters, RRArm
from rrarm.model.generated import GeneratedCodeError
from rrarm.model.robot import Robot

__all__ = ["ArmParameters", "GeneratedCodeError", "RRArm", "Robot"]
