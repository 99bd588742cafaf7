"""Scenario -> SimResult(s)."""
from __future__ import annotations

from rrarm.scenario.schema import Scenario
from rrarm.sim.simulate import SimulationDiverged
from rrarm.sim.simulate import simulate as simulate_loop


def prepare(scenario: Scenario) -> None:
    """Compile what the scenario's runs will need and the cache lacks -- the robot functions of all
    its loops at once, then the loops, in parallel (rrarm.sim.loop_cache.prepare) -- so that a
    first run pays for the slowest build rather than the sum.  Safe to skip: a run compiles what
    it lacks itself.  Errors are left to the run (and to the checks before it)."""
    from rrarm.sim import loop_cache
    from rrarm.sim.simulate import closed_loop
    try:
        plant, reference, sim = scenario.build_plant(), scenario.reference.build(), scenario.simulation
        if getattr(plant, "engine", None) == "mujoco":
            return                 # MuJoCo steps the plant; its run compiles the controller's step
        control = sim.control.build(plant) if sim.control is not None else None
        loops = [closed_loop(plant, c, reference, sim.t_final, sim.dt, sim.output_dt, sim.tau_max, control=control)
                 for c in scenario.build_controllers().values()]
    except Exception:              # noqa: BLE001 -- the run reports it in its own words
        return
    loop_cache.prepare(loops)


def run_scenario(scenario: Scenario, progress: bool = False, compiled: bool = True) -> dict:
    """Run every controller of the scenario on its plant and reference; {label: SimResult}
    (label 'controller' for a single-controller scenario, the compare keys otherwise).
    compiled=False: CasADi evaluates the loop (nothing is compiled; for short previews)."""
    if compiled:
        prepare(scenario)
    plant = scenario.build_plant()
    reference = scenario.reference.build()
    sim = scenario.simulation
    events = scenario.events_for(plant) if scenario.events else ()
    control = sim.control.build(plant) if sim.control is not None else None
    out = {}
    for label, controller in scenario.build_controllers().items():
        name = scenario.name if label == "controller" else f"{scenario.name}:{label}"
        try:
            out[label] = simulate_loop(plant, controller, reference, t_final=sim.t_final, dt=sim.dt,
                                       output_dt=sim.output_dt, events=events, tau_max=sim.tau_max,
                                       state_bound=sim.state_bound, progress=progress, name=name, compiled=compiled,
                                       max_memory_mb=scenario.max_memory_mb, control=control)
        except SimulationDiverged as exc:
            if label == "controller":
                raise
            # Which of the compared controllers diverged (the others may be fine).
            raise SimulationDiverged(exc.time, exc.reason, where=f"compare.{label}") from None
    return out


def simulate(scenario_or_plant, *args, **kwargs):
    """``simulate(scenario)`` -> SimResult (a dict of them for a `compare` scenario), or
    ``simulate(plant, controller, reference, t_final=..., dt=...)`` as rrarm.sim.simulate.simulate."""
    if isinstance(scenario_or_plant, Scenario):
        results = run_scenario(scenario_or_plant, **kwargs)
        return results["controller"] if scenario_or_plant.controller is not None else results
    return simulate_loop(scenario_or_plant, *args, **kwargs)
