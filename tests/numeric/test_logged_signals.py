"""The signals simulate() stores per sample (the applied torque, the desired trajectory, the extra
logged signals) are logged inside the compiled chunk, by the first RK4 stage of each sample
(rrarm.sim.closed_loop.ClosedLoop.sample): they must be the signals of that sample's own state.

    every stored sample, whole chunks, single samples around an event, the last sample
        SimResult's tau, desired and signals == ClosedLoop.signals (CasADi's evaluation, not the
        compiled code) at the stored (x, t)
    broken variant: the signals of the next sample's state differ (the check can see a shift)
"""
from __future__ import annotations

import numpy as np
import pytest

import rrarm
from rrarm.sim.plants import ArmPlant
from rrarm.sim.simulate import ParameterEvent, closed_loop, simulate

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def recomputed(result, loop):
    """{name: (N, size)} of loop.signals at every stored state of ``result``."""
    x = np.hstack([result.q, result.qd, result.xc])
    out = {}
    for i, t in enumerate(result.t):
        values = loop.signals(x[i], t, loop.w)
        values = values if isinstance(values, (list, tuple)) else [values]
        for k, v in enumerate(values):
            out.setdefault(loop.signals.name_out(k), []).append(np.array(v).ravel())
    return {k: np.array(v) for k, v in out.items()}


def stored(result) -> dict:
    out = {"tau": result.tau, **result.desired, **result.signals}
    return {k: np.asarray(v).reshape(len(result.t), -1) for k, v in out.items()}


@pytest.mark.parametrize("scenario", ["adaptive", "opspace"])
def test_stored_signals_are_those_of_each_samples_state(scenario):
    sc = rrarm.load_scenario(ROOT / "scenarios" / f"{scenario}.yaml")
    plant, controller, reference = sc.build_plant(), sc.build_controllers()["controller"], sc.reference.build()
    p_after = tuple(plant.payload_vector(plant.parameter_vector(), 0.5)) if isinstance(plant, ArmPlant) else None
    # 0.57 s at 10 ms: 57 samples in chunks of 20, an event at sample 23 (single samples before it)
    events = (ParameterEvent(0.23, p_after, "grasp"),) if p_after is not None else ()
    kwargs = dict(t_final=0.57, dt=sc.simulation.dt, output_dt=0.01, samples_per_chunk=20)
    result = simulate(plant, controller, reference, events=events, **kwargs)
    loop = closed_loop(plant, controller, reference, kwargs["t_final"], kwargs["dt"], kwargs["output_dt"],
                       samples_per_chunk=20)
    want, got = recomputed(result, loop), stored(result)
    assert set(want) == set(got)
    assert np.abs(result.tau).max() > 0.1, "no torque: the comparison would say nothing"
    for name in want:
        np.testing.assert_allclose(got[name], want[name], rtol=1e-12, atol=1e-12, err_msg=name)
    # broken variant: the signals one sample later are not these
    shifted = np.abs(got["tau"][:-1] - want["tau"][1:]).max()
    assert shifted > 1e-6, shifted
