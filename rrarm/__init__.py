"""rrarm: symbolic dynamics of robot arms compiled to fast numeric code, and the adaptive
controllers of the paper running on it.  See docs/design.md §4 for the public contract.

Layers (docs/design.md §1), imports pointing down only: model < control < sim < identify <
analysis < scenario < stability < sweep < cli.

The public names below are imported on first use (PEP 562), so that `import rrarm` -- which
every command line runs before its main() -- costs little: rrarm-sim installs its signal
handlers within milliseconds of starting, not after CasADi and the compiled binding load."""
from importlib import import_module

_PUBLIC = {
    "ArmParameters": "rrarm.model.arm", "RRArm": "rrarm.model.arm", "Robot": "rrarm.model.robot",
    "GeneratedCodeError": "rrarm.model.generated", "SimResult": "rrarm.sim.result",
    "PhysicalParameterError": "rrarm.model.physical", "MissingFunctionError": "rrarm.model.robot_functions",
    "simulate": "rrarm.scenario.runner", "Scenario": "rrarm.scenario.schema",
    "ScenarioError": "rrarm.scenario.schema", "load_scenario": "rrarm.scenario.schema",
    "SimulationDiverged": "rrarm.sim.simulate",
}
__all__ = list(_PUBLIC)
__version__ = "0.1.0"


def __getattr__(name: str):
    if name in _PUBLIC:
        import_module("rrarm.analysis")    # registers SimResult.metrics() / .plot() with the sim layer
        value = getattr(import_module(_PUBLIC[name]), name)
        globals()[name] = value            # later look-ups skip this function
        return value
    raise AttributeError(f"module 'rrarm' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_PUBLIC])
