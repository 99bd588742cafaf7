"""The sampled-data loop as a structure of the compiled closed loop: new numbers (gains, noise
levels, quantisation steps, torque limits, the seed) share one compiled loop, a new delay or rate
is a new one; a run without `control` is the continuous loop, bit for bit; the compiled controller
step, called once per period from a Python plant loop (ControllerStepper), reproduces the sampled
run."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rrarm.sim import loop_cache
from rrarm.sim.closed_loop import ClosedLoop, buffered
from rrarm.sim.sampled import SampledLoop
from rrarm.sim.sampling import Sampling
from rrarm.sim.simulate import simulate
from rrarm.sim.stepper import ControllerStepper
from tests.sampled.np_sampled import normal
from tests.scenarios.test_reference_stepper import scaled_error, cases

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

BASE = Sampling(500.0, delay_samples=1, noise_q=1e-4, noise_qd=1e-3, resolution=2 * math.pi / 4096,
                saturation=(300.0, 60.0), seed=1)


def test_new_numbers_share_the_loop_and_a_new_delay_does_not():
    plant, _, controller, reference, _, _, _ = cases()["adaptive"]
    run = simulate(plant, controller, reference, t_final=0.2, control=BASE)
    before = loop_cache.build_count()
    changed = [dataclasses.replace(BASE, noise_q=3e-4, noise_qd=(1e-3, 2e-3)),
               dataclasses.replace(BASE, resolution=2 * math.pi / 1024), dataclasses.replace(BASE, saturation=80.0),
               dataclasses.replace(BASE, seed=99)]
    runs = [simulate(plant, controller, reference, t_final=0.2, control=c) for c in changed]
    runs.append(simulate(plant, dataclasses.replace(controller, K_D=2 * controller.K_D), reference, t_final=0.2,
                         control=BASE))
    assert loop_cache.build_count() == before
    for other in runs:                                      # each change does change the run
        assert np.abs(other.tau - run.tau).max() > 1e-6
    simulate(plant, controller, reference, t_final=0.2, control=dataclasses.replace(BASE, delay_samples=2))
    assert loop_cache.build_count() == before + 1


def test_without_control_the_run_is_the_continuous_loop_bit_for_bit():
    """simulate() without control equals the continuous loop's compiled chunk called directly."""
    plant, _, controller, reference, _, _, _ = cases()["mrac"]
    run = simulate(plant, controller, reference, t_final=1.0, samples_per_chunk=50)
    loop = ClosedLoop(plant, controller, reference, dt=1e-3, steps_per_sample=10, samples_per_chunk=50).resolved()
    chunk, w = buffered(loop.compiled().chunk), np.ascontiguousarray(loop.w)
    Z = np.empty((101, loop.nz))
    Z[0] = loop.initial()
    for i in range(2):
        chunk(Z[50 * i], w, Z[50 * i + 1:50 * i + 51])
    assert np.array_equal(run.q, Z[:, :2]) and np.array_equal(run.xc, Z[:, 4:loop.nx])
    assert "control" not in run.meta and "q_meas" not in run.signals


def test_a_python_plant_loop_with_the_compiled_controller_step_reproduces_the_sampled_run():
    """The NumPy arm of the reference stepper, RK4 with the torque held, the sensors (delay, noise,
    quantisation) applied here, ControllerStepper.step once per period: the sampled run to 1e-12."""
    plant, np_plant, controller, reference, _, _, _ = cases()["hybrid"]
    run = simulate(plant, controller, reference, t_final=0.4, control=BASE)
    stepper = ControllerStepper(SampledLoop(plant, controller, reference, BASE, periods_per_sample=5))
    s, n, dt = BASE.sized(2), 2, 1e-3
    delta = np.array(s.resolution)

    def measure(x, k):
        q = x[:n] + np.array(s.noise_q) * [normal(s.seed, 2 * n * k + c) for c in range(n)]
        qd = x[n:] + np.array(s.noise_qd) * [normal(s.seed, 2 * n * k + n + c) for c in range(n)]
        return np.floor(q / delta + 0.5) * delta, qd

    x = np_plant.x0.copy()
    line = [measure(x, 0)] * 2
    Q, TAU = [], []
    for k in range(200):
        tau = stepper.step(k * 2 * dt, *line[0])
        if k % 5 == 0:
            Q.append(x[:n])
            TAU.append(tau)
        for _ in range(2):
            k1 = np_plant.f(0, x, tau)
            k2 = np_plant.f(0, x + dt / 2 * k1, tau)
            k3 = np_plant.f(0, x + dt / 2 * k2, tau)
            k4 = np_plant.f(0, x + dt * k3, tau)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        line = line[1:] + [measure(x, k + 1)]
    assert scaled_error(np.array(Q), run.q[:-1]) < 1e-12
    assert scaled_error(np.array(TAU), run.tau[:-1]) < 1e-12
    assert scaled_error(stepper.xc, run.xc[-1]) < 1e-12
    assert stepper.state_names == run.xc_names
