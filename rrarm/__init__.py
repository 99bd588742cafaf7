"""rrarm: symbolic dynamics of robot arms compiled to fast numeric code, and the adaptive
controllers of the paper running on it.  See docs/design.md §4 for the public contract.

Layers (docs/design.md §1), imports pointing down only: model < control < sim < analysis <
scenario < stability < cli."""
import rrarm.analysis  # noqa: F401 -- registers SimResult.metrics() / .plot()
from rrarm.model.arm import ArmParameters, RRArm
from rrarm.model.generated import GeneratedCodeError
from rrarm.model.robot import Robot
from rrarm.sim.result import SimResult
from rrarm.scenario.runner import simulate
from rrarm.scenario.schema import Scenario, ScenarioError, load_scenario
from rrarm.sim.simulate import SimulationDiverged

__all__ = ["Robot", "RRArm", "ArmParameters", "GeneratedCodeError", "simulate", "load_scenario", "Scenario",
           "ScenarioError", "SimResult", "SimulationDiverged"]
__version__ = "0.1.0"
