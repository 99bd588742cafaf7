"""A preview of a scenario: the same plant, controllers, reference and events on a horizon of a
few output samples, simulated without compiling anything -- the shapes of a run (its signals,
controller states, joints, segments) for checks made before the real run starts: rrarm-sim
--animate draws its animation on it, rrarm-sweep checks its metric names against its metrics.

The events keep their order and their ties but move to the first samples (an event at t = 0
stays there), so the preview's metrics have the run's segments.  What depends on the horizon
itself -- the reference's switch times, hence metrics()'s steps -- does not carry over; callers
count those on the real horizon.
"""
from __future__ import annotations

from rrarm.scenario.runner import run_scenario
from rrarm.scenario.schema import Scenario

SAMPLES = 3          # output samples after the last (moved) event


def preview(scenario: Scenario, samples: int = SAMPLES) -> Scenario:
    """The scenario on (distinct event times + samples) output samples, its events moved to the
    first samples (ties kept, t = 0 kept)."""
    out_dt = float(scenario.simulation.output_dt)
    times = sorted({float(e.time) for e in scenario.events} - {0.0})
    sample_of = {0.0: 0, **{t: k + 1 for k, t in enumerate(times)}}
    events = [e.model_copy(update={"time": sample_of[float(e.time)] * out_dt}) for e in scenario.events]
    horizon = (len(times) + samples) * out_dt
    if horizon >= float(scenario.simulation.t_final):
        return scenario
    sim = scenario.simulation.model_copy(update={"t_final": horizon})
    return scenario.model_copy(update={"simulation": sim, "events": events})


def run_preview(scenario: Scenario, samples: int = SAMPLES) -> dict:
    """{label: SimResult} of the preview, run on CasADi's own evaluation (no C compiled)."""
    return run_scenario(preview(scenario, samples), compiled=False)
