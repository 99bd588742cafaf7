"""A run on a MuJoCo plant (rrarm.sim.mujoco_plant, docs/mujoco.md): the scenario's controller,
compiled (rrarm.sim.stepper.ControllerStepper: one call per control period), drives MuJoCo's
physics through its bindings.  Per period k (T = m dt):

    y_k  = measure(qpos, qvel, noise_k)                the sampled loop's sensor path (compiled
                                                       Function: noise, quantisation), then the
                                                       delay line: the controller reads y_(k-d)
    tau_k, xc_(k+1) = step(t_k, y_(k-d), xc_k)         rrarm.sim.discrete's step (as in rrarm-export)
    qfrc_applied = tau_k; mj_step m times              MuJoCo's integrator with its timestep = dt

This is the one loop of rrarm with a Python call per period (the plant is MuJoCo's, stepped by its
own bindings).  The samples are laid out as the sampled-data loop's z = (x, xc, n, p, B) of the
same controller on rrarm's model of the robot (its twin), so that the result is a SimResult like
any other: the logged signals (tau, the desired signals, q_meas, ...) are that loop's functions of
z; p holds the robot's nominal parameters (the truth is the model file).
"""
from __future__ import annotations

import numpy as np

from rrarm.sim import grid, noise


def twin_loop(plant, controller, reference, control, dt: float, output_dt: float, samples_per_chunk: int = 500):
    """The sampled-data loop of the same controller on rrarm's model of plant's robot."""
    from rrarm.sim.sampled import SampledLoop
    from rrarm.sim.sampling import Sampling
    if control is None:
        control = Sampling(1.0 / dt)            # one controller call per step of dt
    _, per_sample = grid.check_control(dt, output_dt, control.rate)
    return SampledLoop(plant.model_plant, controller, reference, control, dt=dt, periods_per_sample=per_sample,
                       samples_per_chunk=samples_per_chunk).resolved()


def simulate_mujoco(plant, controller, reference, t_final: float, dt: float, output_dt: float, n_samples: int,
                    control=None, events: tuple = (), tau_max=None, state_bound: float = 1e6, name: str = "run",
                    compiled: bool = True):
    """The SimResult of the closed loop on plant (a MujocoPlant) from 0 to t_final (module docstring);
    rrarm.sim.simulate.simulate checks the grid and hands a MuJoCo plant here."""
    import mujoco

    from rrarm.sim.closed_loop import buffered
    from rrarm.sim.result import SimResult
    from rrarm.sim.simulate import SimulationDiverged, _check
    from rrarm.sim.stepper import ControllerStepper
    if events:
        raise ValueError("events: payload events change rrarm's plant; a MuJoCo plant's payload is a body of its model")
    if tau_max is not None:
        raise ValueError("tau_max: on a MuJoCo plant the held torque is limited by control.saturation; give it there")
    loop = twin_loop(plant, controller, reference, control, dt, output_dt)
    if loop.measured:
        raise ValueError(f"controller: it reads {', '.join(k for k, _ in loop.measured)}, which a MuJoCo plant "
                         "does not measure")
    model = plant.load(dt)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = plant.q0, plant.qd0
    mujoco.mj_forward(model, data)
    stepper = ControllerStepper(loop, compiled=compiled)
    m, per_sample, d = loop.steps_per_period, loop.periods_per_sample, loop.sampling.delay_samples
    n, w = loop.n, np.ascontiguousarray(loop.w)
    sensor = Sensor(loop)
    p = plant.parameter_vector()
    unstable = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS)

    B = np.tile(sensor.read(data.qpos, data.qvel, 0), d + 1)       # before t = 0: the first measurement
    ny = loop.n_y
    Z = np.empty((n_samples + 1, loop.nz))
    periods = n_samples * per_sample
    count = 0
    for k in range(periods + 1):
        if k % per_sample == 0:
            Z[k // per_sample] = np.concatenate([data.qpos, data.qvel, stepper.xc, [count], p, B])
            if not (np.isfinite(Z[k // per_sample]).all() and np.abs(data.qvel).max(initial=0) <= state_bound):
                break
        if k == periods:
            break
        tau = stepper.step(count * dt, B[0:n], B[n:2 * n])
        data.qfrc_applied[:] = tau
        for _ in range(m):
            mujoco.mj_step(model, data)
        count += m
        if any(data.warning[w].number for w in unstable):
            # MuJoCo resets an unstable state to the model's qpos0: a divergence, not a new start.
            raise SimulationDiverged(count * dt, f"MuJoCo reports the simulation unstable (MuJoCo plant {plant.model})")
        B = np.concatenate([B[ny:], sensor.read(data.qpos, data.qvel, k + 1)])
    last = k // per_sample
    try:
        _check(Z[1:last + 1], (1 + np.arange(last)) * output_dt, state_bound, loop.nx)
    except SimulationDiverged as exc:
        raise SimulationDiverged(exc.time, f"{exc.reason} (MuJoCo plant {plant.model})") from None
    if last < n_samples:
        raise SimulationDiverged((last + 1) * output_dt, f"state is NaN/Inf (MuJoCo plant {plant.model})")
    # The logged signals of each stored sample, from its z (rrarm's sampled loop's signal function).
    S = np.empty((n_samples + 1, sum(size for _, size in loop.signal_layout)))
    signals = buffered(loop.signal_vector)
    for r in range(n_samples + 1):
        signals(Z[r], w, S[r])
    result = SimResult.from_states(loop, Z, S, name=name, events=())
    result.meta.update(plant="mujoco", model=str(plant.model), integrator=_integrator(model),
                       timestep=float(model.opt.timestep))
    return result


def _integrator(model) -> str:
    import mujoco
    return mujoco.mjtIntegrator(int(model.opt.integrator)).name.removeprefix("mjINT_")


class Sensor:
    """y of period k from MuJoCo's qpos, qvel: the sampled loop's measure Function (its noise of
    rrarm.sim.noise for that period, its quantisation), called through buffers."""

    def __init__(self, loop):
        self.loop, self.n_noise = loop, loop.n_noise
        self.seed = loop.sampling.seed
        self.w = np.ascontiguousarray(loop.w)
        self.x = np.empty(2 * loop.n)
        self.y = np.empty(loop.n_y)
        self.nu = np.zeros(self.n_noise)
        self._buffer, self._evaluate = loop.measure.buffer()

    def read(self, qpos, qvel, k: int) -> np.ndarray:
        n = self.loop.n
        self.x[:n], self.x[n:] = qpos, qvel
        if self.n_noise:
            self.nu[:] = noise.normals(self.seed, k, 1, self.n_noise)[0]
        for i, a in enumerate((self.x, self.w, self.nu)):
            self._buffer.set_arg(i, memoryview(a))
        self._buffer.set_res(0, memoryview(self.y))
        self._evaluate()
        return self.y.copy()

