"""The compiled sampled-data loop (rrarm.sim.sampled) against the NumPy stepper of
tests/sampled/np_sampled.py, written from docs/sampled.md: every law of the continuous reference
stepper's cases, at 500 Hz on a 1 ms RK4 grid (computed torque's K_D = 1000 at 1 kHz: K_D T must stay below 2 / (1 +
delay)) with one period of delay, noise, quantisation and saturation; then each of noise, quantisation, saturation and delay alone.  Same arithmetic, so
they agree to rounding (1e-9 of each signal's scale; measured ~1e-14).  Broken variants of the
stepper (a period less delay, explicit Euler for the PID filters) are caught.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rrarm.sim import noise
from rrarm.sim.sampling import Sampling
from rrarm.sim.simulate import simulate
from tests.sampled.np_sampled import GAMMA, mix, normal, np_sampled, np_step
from tests.scenarios.test_reference_stepper import DT, OUTPUT_DT, T_FINAL, NpModelReference, NpPID, cases, scaled_error

TOL = 1e-9
ARM_RES = 2 * math.pi / 4096                   # a 12-bit encoder
ALL = {"rate": 500.0, "delay_samples": 1, "noise_q": 2e-4, "noise_qd": 2e-3, "saturation": (300.0, 60.0), "seed": 11}
RATE = {"computed_torque": 1000.0}
LAWS = ("computed_torque", "pd", "adaptive", "mrac", "pid_model_reference", "hybrid", "linear_mrac", "pid_linear")
ALONE = {"noise": {"rate": 500.0, "noise_q": (1e-3, 5e-4), "noise_qd": 1e-2, "seed": 5},
         "quantisation": {"rate": 500.0, "resolution": 2 * math.pi / 256},
         "saturation": {"rate": 500.0, "saturation": (100.0, 30.0)},
         "delay": {"rate": 1000.0, "delay_samples": 2}}


def _resolution(plant):
    return ARM_RES if plant.kind != "linear" else 1e-3


def _run(name, settings):
    plant, np_plant, controller, reference, kwargs, np_law, np_ref = cases()[name]
    kwargs = {k: v for k, v in kwargs.items() if k != "tau_max"}
    control = Sampling(**settings)
    run = simulate(plant, controller, reference, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT, control=control, **kwargs)
    s = control.sized(2)
    ref = np_sampled(np_plant, np_law, np_ref, controller.initial_state(), T_FINAL, DT, OUTPUT_DT, s.rate,
                     s.delay_samples, s.noise_q, s.noise_qd, s.resolution, s.saturation, s.seed)
    return plant, controller, run, ref


def _errors(plant, run, ref):
    t, X, tau, Y = ref
    assert np.array_equal(run.t, t)
    nxp = plant.n_states
    return {"q": scaled_error(run.q, X[:, 0:2]), "qd": scaled_error(run.qd, X[:, 2:4]),
            "xc": scaled_error(run.xc, X[:, nxp:]), "tau": scaled_error(run.tau, tau),
            "q_meas": scaled_error(run.signals["q_meas"], Y[:, :2]), "qd_meas": scaled_error(run.signals["qd_meas"], Y[:, 2:])}


@pytest.fixture(scope="module", params=LAWS)
def law_case(request):
    plant = cases()[request.param][0]
    settings = {**ALL, "rate": RATE.get(request.param, ALL["rate"]), "resolution": _resolution(plant)}
    return (request.param, *_run(request.param, settings))


def test_every_law_sampled_equals_numpy(law_case):
    name, plant, controller, run, ref = law_case
    errors = _errors(plant, run, ref)
    assert max(errors.values()) < TOL, f"{name}: {errors}"
    assert np.abs(run.q).max() > 1e-2                     # the run moves
    if run.xc.shape[1]:
        assert np.abs(run.xc[-1] - run.xc[0]).max() > 1e-3
    q_meas = run.signals["q_meas"]
    k = q_meas / _resolution(plant)
    assert np.abs(k - np.round(k)).max() < 1e-6           # what the controller read is quantised


@pytest.mark.parametrize("feature", list(ALONE))
def test_each_feature_alone_equals_numpy(feature):
    plant, controller, run, ref = _run("adaptive", ALONE[feature])
    errors = _errors(plant, run, ref)
    assert max(errors.values()) < TOL, f"{feature}: {errors}"
    q_meas, q = run.signals["q_meas"], run.q
    if feature == "noise":                                # the reading is off by about the noise level
        assert 2e-4 < np.std(q_meas[:, 1] - q[:, 1]) < 1e-3
    if feature == "quantisation":
        assert 0 < np.abs(q_meas - q).max() <= math.pi / 256 + 1e-12
    if feature == "saturation":
        assert np.abs(run.tau[:, 0]).max() == pytest.approx(100.0) and np.all(np.abs(run.tau) <= [120.0, 30.0])
    if feature == "delay":                                # the reading is the state of 2 periods before
        i = 10                                            # sample 10 = period 100
        assert np.abs(q_meas[i] - q[i]).max() > 1e-4


def euler_filters(law, T, t, q, qd, xc, ref):
    """np_step with explicit Euler for PID's derivative filters too."""
    if isinstance(law, NpPID):
        tau, dot = law.law(t, q, qd, xc, ref)
        return tau, xc + T * dot
    if isinstance(law, NpModelReference):
        tau, nxt = np_step(law, T, t, q, qd, xc, ref)
        _, inner = euler_filters(law.inner, T, t, q, qd, xc[4:], {**ref, **law.desired(xc, ref)})
        return tau, np.concatenate([nxt[:4], inner])
    return np_step(law, T, t, q, qd, xc, ref)


def test_a_wrong_delay_or_filter_rule_is_caught():
    """The stepper with one period of delay less disagrees with the loop by far more than the
    tolerance; with explicit Euler for PID's derivative filters (N T = 974 x 5 ms = 4.9 at 200 Hz,
    |1 - N T| > 1) it diverges, where the trapezoidal rule of the loop stays bounded."""
    plant, np_plant, controller, reference, _, np_law, np_ref = cases()["pid_model_reference"]
    run = simulate(plant, controller, reference, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT,
                   control=Sampling(200.0, delay_samples=1))
    x0 = controller.initial_state()
    fine = np_sampled(np_plant, np_law, np_ref, x0, T_FINAL, DT, OUTPUT_DT, 200.0, 1)
    assert max(_errors(plant, run, fine).values()) < TOL
    early = np_sampled(np_plant, np_law, np_ref, x0, T_FINAL, DT, OUTPUT_DT, 200.0, 0)
    assert max(_errors(plant, run, early).values()) > 1e-4
    assert np.all(np.isfinite(run.xc)) and np.abs(run.q).max() < 2.0
    with pytest.raises(ValueError, match="NaN or Inf"), np.errstate(all="ignore"):
        np_sampled(np_plant, np_law, np_ref, x0, T_FINAL, DT, OUTPUT_DT, 200.0, 1, law_step=euler_filters)


def test_compiled_equals_casadi_vm():
    plant, _, controller, reference, _, _, _ = cases()["hybrid"]
    control = Sampling(**{**ALL, "resolution": ARM_RES})
    fast = simulate(plant, controller, reference, t_final=0.5, control=control)
    slow = simulate(plant, controller, reference, t_final=0.5, control=control, compiled=False)
    for key in ("q", "qd", "xc", "tau"):
        assert scaled_error(getattr(slow, key), getattr(fast, key)) < TOL, key


def test_noise_generator():
    """splitmix64's published first output for seed 0 (0xE220A8397B1DCDAF); rrarm.sim.noise equals
    the Python-integer generator; its normals have mean 0 and variance 1; any stretch is the same
    as part of a longer one (counter-based)."""
    assert mix(GAMMA) == 0xE220A8397B1DCDAF
    assert int(noise.mix(np.array([GAMMA], dtype=np.uint64))[0]) == 0xE220A8397B1DCDAF
    block = noise.normals(7, 3, 5, 4)
    assert np.allclose(block, [[normal(7, (3 + k) * 4 + c) for c in range(4)] for k in range(5)], rtol=0, atol=1e-15)
    many = noise.normals(123, 0, 50_000, 2).ravel()
    assert abs(many.mean()) < 4 / math.sqrt(many.size) and abs(many.var() - 1) < 4 * math.sqrt(2 / many.size)
    assert np.array_equal(noise.normals(123, 100, 10, 2), noise.normals(123, 0, 200, 2)[100:110])
