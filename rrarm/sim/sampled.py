"""The sampled-data closed loop (docs/sampled.md): the controller runs at t_k = k T on the sensors
of t_(k - d) (noise and quantisation applied), its torque is held (zero-order hold, saturated) over
[t_k, t_k + T), the plant is integrated by RK4 with step dt (T = m dt), and the controller's states
advance once per period (rrarm.sim.discrete).  Compiled once per structure like the continuous loop
(rrarm.sim.closed_loop, whose twins, w and cache it reuses): the rate, the delay and which of noise
and quantisation are present are structure; gains, noise levels, quantisation steps and torque
limits are numbers of w.

    z = (x_plant, xc, n, p, B),   B = (y_(k-d), ..., y_k),   y = (q_meas, qd_meas[, measured])

n counts RK4 steps (t_k = n dt, as in the continuous loop), B holds the last d + 1 measurements.

    period: (z_k, w[, noise]) -> z_(k+1)
        (tau_k, xc_(k+1)) = step(t_k, y_(k-d), xc_k)          the controller (rrarm.sim.discrete)
        x_plant: m RK4 steps of dt with tau_k held
        y_(k+1) = measure(x_plant(t_(k+1)), noise_(k+1)),  B shifted by one
    sample: periods_per_sample periods;  chunk: samples_per_chunk samples (M columns kept)

The noise of period k is the unit normals of rrarm.sim.noise for that period, passed in per chunk
(`feed`), scaled by the standard deviations in w.  Before t = 0 the sensors read the first
measurement: B_0 = (y_0, ..., y_0).  Logged at t_k: the torque applied on [t_k, t_k + T), the
desired signals, the plant's and controller's extra signals (from the true state), and q_meas,
qd_meas: what the controller read.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from rrarm.sim import arguments, grid, loop_cache, noise
from rrarm.sim.closed_loop import ClosedLoop, Structure
from rrarm.sim.discrete import ControllerStep, measured_sizes
from rrarm.sim.sampling import Sampling


@dataclass(frozen=True)
class SampledLoop:
    plant: object
    controller: object
    reference: object
    sampling: Sampling
    dt: float = 1e-3
    periods_per_sample: int = 10
    samples_per_chunk: int = 500
    parametric: bool = True

    def __post_init__(self):
        if not isinstance(self.sampling, Sampling):
            raise ValueError(f"sampling must be a rrarm.sim.sampling.Sampling, got {type(self.sampling).__name__}")
        arguments.positive("dt", self.dt)
        arguments.count("periods_per_sample", self.periods_per_sample)
        object.__setattr__(self, "sampling", self.sampling.sized(self.plant.n))
        self.continuous                     # the arguments' checks (rrarm.sim.arguments)

    # -- sizes ---------------------------------------------------------------------------------------
    @cached_property
    def steps_per_period(self) -> int:
        return grid.check_control(self.dt, self.periods_per_sample / self.sampling.rate, self.sampling.rate)[0]

    @cached_property
    def continuous(self) -> ClosedLoop:
        """The continuous loop of the same parts: its twins, w and checks (its torque limit is the
        saturation)."""
        return ClosedLoop(self.plant, self.controller, self.reference, dt=self.dt, steps_per_sample=self.steps_per_period,
                          samples_per_chunk=self.samples_per_chunk, tau_max=self.sampling.saturation,
                          parametric=self.parametric)

    @cached_property
    def measured(self) -> tuple:
        """((name, size), ...) of the plant's sensor signals the law reads, sampled beside q, qd."""
        sizes = measured_sizes(self.plant)
        return sizes if ControllerStep(self.continuous, self.sampling.period, sizes).reads_measured() else ()

    @property
    def n(self) -> int:
        return self.plant.n

    @property
    def nx(self) -> int:
        return self.continuous.nx          # the same plant and controller states

    @property
    def n_p(self) -> int:
        return self.continuous.n_p

    @property
    def n_y(self) -> int:
        return 2 * self.n + sum(size for _, size in self.measured)

    @property
    def nz(self) -> int:
        return self.nx + 1 + self.n_p + (self.sampling.delay_samples + 1) * self.n_y

    @property
    def n_noise(self) -> int:
        return 2 * self.n if self.sampling.noisy else 0

    # -- the structure and its numbers -------------------------------------------------------------
    @cached_property
    def structure(self) -> Structure:
        base = self.continuous.structure
        w = np.concatenate([base.w, self.sampling.sensor_numbers()])
        if base.digest is None:
            return Structure(None, None, w, base.sizes, base.parametric, base.constants)
        what = ("rrarm sampled loop", base.signal_digest, self.sampling.key(), self.measured, self.nz)
        steps = (float(self.dt).hex(), self.steps_per_period, int(self.periods_per_sample), int(self.samples_per_chunk))
        return Structure(hashlib.sha256(repr((what, steps)).encode()).hexdigest(),
                         hashlib.sha256(repr(what).encode()).hexdigest(), w, base.sizes, base.parametric, base.constants)

    @property
    def w(self) -> np.ndarray:
        return self.structure.w

    @property
    def nw(self) -> int:
        return len(self.structure.w)

    @property
    def nw_controller(self) -> int:
        """The entries of w the controller's step reads (the continuous loop's w); the sensor's follow."""
        return len(self.continuous.structure.w)

    def initial(self) -> np.ndarray:
        """z_0: the plant's and controller's initial states, and B filled with y_0."""
        xp0 = self.plant.initial_state()
        nu0 = noise.normals(self.sampling.seed, 0, 1, self.n_noise)[0] if self.n_noise else np.zeros(0)
        y0 = np.asarray(self.measure(xp0, self.w, nu0), float).ravel()
        return np.concatenate([xp0, self.controller.initial_state(), [0.0], self.plant.parameter_vector(),
                               np.tile(y0, self.sampling.delay_samples + 1)])

    def feed(self, i: int, count: int) -> tuple:
        """The chunk's inputs beside (z, w) for the `count` samples after sample i: the unit normals of
        their periods, (count * periods_per_sample, 2n) -- or nothing without noise."""
        if not self.n_noise:
            return ()
        k = self.periods_per_sample
        return (noise.normals(self.sampling.seed, i * k + 1, count * k, self.n_noise),)

    # -- the functions -------------------------------------------------------------------------------
    @cached_property
    def controller_step(self) -> ca.Function:
        """(t, q, qd, xc, w_controller[, measured]) -> (tau, xc_next): rrarm.sim.discrete's step, the
        function an exported controller computes."""
        loop_cache.count("graphs")
        return ControllerStep(self.continuous, self.sampling.period, self.measured).function()

    @cached_property
    def plant_step(self) -> ca.Function:
        """(x, tau, p) -> x one classical RK4 step of dt later, tau held."""
        x, p = ca.SX.sym("x", self.plant.n_states), ca.SX.sym("p", self.n_p)
        tau, h = ca.SX.sym("tau", self.n), self.dt
        f = self.plant.dynamics
        k1 = f(x, tau, p)
        k2 = f(x + h / 2 * k1, tau, p)
        k3 = f(x + h / 2 * k2, tau, p)
        k4 = f(x + h * k3, tau, p)
        return ca.Function("rrarm_sd_plant", [x, tau, p], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)],
                           ["x", "tau", "p"], ["x_next"])

    @cached_property
    def measure(self) -> ca.Function:
        """(x_plant, w, noise) -> y = (q + noise_q, qd + noise_qd, measured), q rounded to the
        quantisation step: floor(q / delta + 1/2) delta."""
        n, s = self.n, self.sampling
        xp, w, nu = ca.SX.sym("x", self.plant.n_states), ca.SX.sym("w", self.nw), ca.SX.sym("noise", self.n_noise)
        q, qd = self.plant.outputs(xp)
        sensor, k = w[self.nw_controller:], 0
        if s.noisy:
            q, qd, k = q + sensor[0:n] * nu[0:n], qd + sensor[n:2 * n] * nu[n:2 * n], 2 * n
        if s.resolution is not None:
            delta = sensor[k:k + n]
            q = ca.floor(q / delta + 0.5) * delta
        extra = self.plant.measured(xp) if self.measured else {}
        return ca.Function("rrarm_sd_measure", [xp, w, nu], [ca.vertcat(q, qd, *(extra[m] for m, _ in self.measured))],
                           ["x", "w", "noise"], ["y"])

    def _parts(self, z):
        """(x_plant, xc, n, p, B) of z."""
        a, b, c = self.plant.n_states, self.nx, self.nx + 1 + self.n_p
        return z[:a], z[a:b], z[b], z[b + 1:c], z[c:]

    def _controller_inputs(self, z, w):
        """The step's inputs at z: (t_k, q, qd, xc, w_controller[, measured]) from the oldest y of B."""
        _, xc, count, _, B = self._parts(z)
        n = self.n
        inputs = [count * self.dt, B[0:n], B[n:2 * n], xc, w[:self.nw_controller]]
        return inputs + ([B[2 * n:self.n_y]] if self.measured else [])

    @cached_property
    def period(self) -> ca.Function:
        z, w, nu = ca.MX.sym("z", self.nz), ca.MX.sym("w", self.nw), ca.MX.sym("noise", self.n_noise)
        xp, _, count, p, B = self._parts(z)
        tau, xc_next = self.controller_step(*self._controller_inputs(z, w))
        for _ in range(self.steps_per_period):
            xp = self.plant_step(xp, tau, p)
        y = self.measure(xp, w, nu)
        z_next = ca.vertcat(xp, xc_next, count + self.steps_per_period, p, B[self.n_y:], y)
        return ca.Function("rrarm_sd_period", [z, w, nu], [z_next], ["z", "w", "noise"], ["z_next"])

    def _sample_logged(self, noise_input: bool) -> ca.Function:
        """(z, w[, noise (n_noise, periods_per_sample)]) -> (z one stored sample later, the signals
        at z): periods_per_sample period calls, each with its column of the noise (an input
        without noise only when noise_input: the chunk's sample function)."""
        k = self.periods_per_sample
        z, w = ca.MX.sym("z", self.nz), ca.MX.sym("w", self.nw)
        nu = ca.MX.sym("noise", self.n_noise, k) if self.n_noise or noise_input else None
        out = z
        for j in range(k):
            out = self.period(out, w, ca.MX(0, 1) if nu is None else nu[:, j])
        inputs, names = ([z, w], ["z", "w"]) if nu is None else ([z, w, nu], ["z", "w", "noise"])
        name = "rrarm_sd_sample" if noise_input else "rrarm_cl_sample"
        return ca.Function(name, inputs, [out, self.signal_vector(z, w)], names, ["z_next", "s"])

    @cached_property
    def sample(self) -> ca.Function:
        """(z, w[, noise (2n, periods_per_sample)]) -> (z one stored sample later, the signals at z)."""
        return self._sample_logged(noise_input=False)

    @cached_property
    def chunk(self) -> ca.Function:
        """(z, w[, noise (2n, samples_per_chunk * periods_per_sample)]) -> (Z, S): the
        samples_per_chunk samples after z, (nz, M), and the signals of the M states they start
        from (z and the first M - 1 of Z), (n_sig, M)."""
        M, k = self.samples_per_chunk, self.periods_per_sample
        z, w = ca.MX.sym("z", self.nz), ca.MX.sym("w", self.nw)
        nu = ca.MX.sym("noise", self.n_noise, M * k) if self.n_noise else None
        inner = self._sample_logged(noise_input=True)
        out, Z, S = z, [], []
        for j in range(M):
            out, s = inner(out, w, ca.MX(0, k) if nu is None else nu[:, j * k:(j + 1) * k])
            Z.append(out)
            S.append(s)
        inputs, names = ([z, w], ["z", "w"]) if nu is None else ([z, w, nu], ["z", "w", "noise"])
        return ca.Function("rrarm_cl_chunk", inputs, [ca.horzcat(*Z), ca.horzcat(*S)], names, ["Z", "S"])

    # -- logged signals ----------------------------------------------------------------------------
    @cached_property
    def _logged(self) -> tuple:
        """(z, w, tau, desired, extra): the symbols and the logged expressions at t_k."""
        controller, reference, _, wb = self.continuous._symbolic
        z = ca.SX.sym("z", self.nz)
        w = ca.vertcat(wb, ca.SX.sym("w_sensor", self.nw - self.nw_controller))
        xp, xc, count, _, _ = self._parts(z)
        inputs = self._controller_inputs(z, w)
        tau = self.controller_step(*inputs)[0]
        t = inputs[0]
        ref = reference.signals(t)
        des = controller.desired(t, xc, ref)
        q, qd = self.plant.outputs(xp)
        if hasattr(self.plant, "measured"):
            ref = {**ref, **self.plant.measured(xp)}
        extra = dict(self.plant.logged(xp)) if hasattr(self.plant, "logged") else {}
        if hasattr(controller, "logged"):
            extra.update(controller.logged(t, q, qd, xc, ref))
        extra.update(q_meas=inputs[1], qd_meas=inputs[2])
        clash = sorted(set(extra) & {"tau", *des})
        if clash:
            raise ValueError(f"logged signals {clash} clash with the desired signals")
        return z, w, tau, des, extra

    @cached_property
    def signals(self) -> ca.Function:
        """(z, w) -> named logged signals: tau (applied on [t_k, t_k + T)), the desired signals, the extra ones."""
        z, w, tau, des, extra = self._logged
        return ca.Function("rrarm_cl_signals", [z, w], [tau, *des.values(), *extra.values()], ["z", "w"],
                           ["tau", *des, *extra])

    @cached_property
    def extra(self) -> ca.Function:
        w = ca.SX.sym("w", self.nw)
        names = list(self._logged[4])
        return ca.Function("rrarm_cl_extra", [w], [ca.SX(0, 1) for _ in names], ["w"], names)

    @cached_property
    def signal_vector(self) -> ca.Function:
        z, w = ca.SX.sym("z", self.nz), ca.SX.sym("w", self.nw)
        outs = self.signals(z, w)
        outs = outs if isinstance(outs, (list, tuple)) else [outs]
        return ca.Function("rrarm_cl_sig", [z, w], [ca.vertcat(*(ca.vec(o) for o in outs))], ["z", "w"], ["s"])

    @cached_property
    def layout_function(self) -> ca.Function:
        """w -> zeros shaped and named as the outputs of `signals` (their layout in the compiled library)."""
        f, w = self.signals, ca.SX.sym("w", self.nw)
        return ca.Function("rrarm_cl_layout", [w], [ca.SX.zeros(f.sparsity_out(i).shape) for i in range(f.n_out())],
                           ["w"], [f.name_out(i) for i in range(f.n_out())])

    @property
    def signal_layout(self) -> tuple:
        return loop_cache.layout(self)[0]

    @property
    def extra_signal_names(self) -> tuple:
        return loop_cache.layout(self)[1]

    @property
    def stored_columns(self) -> int:
        return self.nz + sum(size for _, size in self.signal_layout)

    # -- compiled functions (rrarm.sim.loop_cache: one per structure) -----------------------------
    def functions(self):
        return loop_cache.functions(self, compiled=False)

    def compiled(self):
        return loop_cache.functions(self, compiled=True)

    def resolved(self) -> "SampledLoop":
        return loop_cache.resolved(self)
