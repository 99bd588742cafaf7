"""Reference signals as CasADi expressions of time t.  signals(t) returns a dict with
q_d, qd_d, qdd_d (desired trajectories) and/or r (command into a reference model).  The
joint-space ones have one entry per joint (``n``); the task-space and force ones are the RR arm's.
Every class opts in to the one compiled loop per structure (``parametric = True``, rrarm.sim.twin):
its numbers may be CasADi symbols, so the signals are built with CasADi operations only."""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from rrarm.control.base import as_ca


@dataclass(frozen=True)
class Sinusoid:
    """q_d,i = A_i sin(w_i t), one per joint; paper eq. 23 (the default, 2 joints): A = (0.4, -0.5),
    w = (0.4 pi, 0.5 pi).  A prismatic joint's A_i is in metres."""

    amplitude: tuple = (0.4, -0.5)
    omega: tuple = (0.4 * np.pi, 0.5 * np.pi)
    parametric = True        # amplitudes and frequencies may be symbols (rrarm.sim.twin)

    def __post_init__(self):
        if len(self.amplitude) != len(self.omega):
            raise ValueError(f"amplitude and omega must have one entry per joint, got {len(self.amplitude)} "
                             f"and {len(self.omega)}")

    @property
    def n(self) -> int:
        return len(self.amplitude)

    def signals(self, t) -> dict:
        A, w = as_ca(self.amplitude), as_ca(self.omega)
        return {"q_d": A * ca.sin(w * t), "qd_d": A * w * ca.cos(w * t), "qdd_d": -A * w**2 * ca.sin(w * t)}

    def time_scales(self) -> list:
        """(field, seconds, what) of the shortest times the stepper must resolve (rrarm.sim.limits)."""
        return [("omega", 2 * math.pi / abs(w), "period (2 pi / omega)") for w in self.omega if w != 0]


@dataclass(frozen=True)
class Fourier:
    """A finite Fourier series per joint (Swevers, Ganseman, Tukel, De Schutter, Van Brussel 1997),
    the excitation trajectory of identification (rrarm.identify.excitation, docs/identification.md):

        q_d,i(t)   = q0_i + sum_l [ a_il / (w l) sin(w l t) - b_il / (w l) cos(w l t) ]
        qd_d,i(t)  = sum_l [ a_il cos(w l t) + b_il sin(w l t) ]
        qdd_d,i(t) = sum_l w l [ -a_il sin(w l t) + b_il cos(w l t) ]

    w = 2 pi / period, l = 1..L harmonics; a and b are n rows of L coefficients [rad/s] (m/s for a
    prismatic joint).  Periodic with `period`, so a measurement over whole periods can be averaged."""

    q0: tuple
    a: tuple
    b: tuple
    period: float = 10.0
    parametric = True        # q0, coefficients and period may be symbols (rrarm.sim.twin)

    def __post_init__(self):
        n, L = len(self.q0), len(self.a[0]) if self.a else 0
        if len(self.a) != n or len(self.b) != n or L == 0 or any(len(r) != L for r in (*self.a, *self.b)):
            raise ValueError(f"a and b must be {n} rows (one per joint) of the same number of harmonics")
        if not self.period > 0:
            raise ValueError(f"period must be positive, got {self.period}")

    @property
    def n(self) -> int:
        return len(self.q0)

    @property
    def harmonics(self) -> int:
        return len(self.a[0])

    @property
    def peaks(self) -> tuple:
        """(sup |q_d|, sup |qd_d|, sup |qdd_d|) per joint over all t, from the amplitude
        r_il = sqrt(a_il^2 + b_il^2) of each harmonic: |q0_i| + sum_l r_il / (w l), sum_l r_il and
        sum_l w l r_il.  The bound rrarm-verify reads (rrarm.sim.reference_specs)."""
        w = 2 * np.pi / float(self.period)
        l = np.arange(1, self.harmonics + 1)
        r = np.hypot(np.asarray(self.a, float), np.asarray(self.b, float))
        return (np.abs(np.asarray(self.q0, float)) + (r / (w * l)).sum(axis=1), r.sum(axis=1), (r * w * l).sum(axis=1))

    def signals(self, t) -> dict:
        L = self.harmonics
        w = 2 * np.pi / as_ca(self.period)
        q, qd, qdd = as_ca(self.q0) + 0 * t, 0 * t, 0 * t
        for l in range(1, L + 1):
            a = ca.vertcat(*(row[l - 1] for row in self.a))
            b = ca.vertcat(*(row[l - 1] for row in self.b))
            c, s = ca.cos(w * l * t), ca.sin(w * l * t)
            q = q + (a * s - b * c) / (w * l)
            qd = qd + a * c + b * s
            qdd = qdd + w * l * (b * c - a * s)
        return {"q_d": q, "qd_d": qd, "qdd_d": qdd}

    def time_scales(self) -> list:
        return [("period", self.period / self.harmonics, "period of the highest harmonic (period / L)")]


@dataclass(frozen=True)
class Setpoint:
    """A constant desired position (regulation, PD of eqs. 1-4)."""

    q_d: tuple = (0.0, 0.0)
    parametric = True

    @property
    def n(self) -> int:
        return len(self.q_d)

    def signals(self, t) -> dict:
        z = ca.DM.zeros(self.n)
        return {"q_d": as_ca(self.q_d) + 0 * t, "qd_d": z + 0 * t, "qdd_d": z + 0 * t}


@dataclass(frozen=True)
class Pulse:
    """One square pulse train: `low` until `delay`, then `high` for `width` seconds of every
    `period`, `low` otherwise.  So the level switches at delay + k period and delay + width + k period."""

    low: float = 0.0
    high: float = 1.0
    period: float = 100.0
    width: float = 50.0
    delay: float = 0.0
    parametric = True

    def __call__(self, t):
        phase = ca.fmod(t - self.delay, self.period)
        on = ca.logic_and(t >= self.delay, phase < self.width)
        return ca.if_else(on, self.high, self.low)

    def time_scales(self) -> list:
        return [("period", self.period, "period"), ("width", self.width, "width"),
                ("width", self.period - self.width, "low time (period - width)")]

    def switch_count(self, t_final: float) -> float:
        """An upper bound of len(switch_times(t_final)), without listing them."""
        if self.delay > t_final:
            return 0
        return 2 * (math.floor((t_final - self.delay) / self.period) + 1)

    def switch_times(self, t_final: float) -> list[float]:
        out, k = [], 0
        while self.delay + k * self.period <= t_final:
            base = self.delay + k * self.period
            out += [x for x in (base, base + self.width) if x <= t_final]
            k += 1
        return out


@dataclass(frozen=True, init=False)
class PulseTrains:
    """r = (r1(t), .., rn(t)), one pulse train per joint, for a reference model (paper Fig. 4:
    PulseTrains(r1, r2)); the trains are also attributes r1, r2, ..."""

    trains: tuple
    parametric = True

    def __init__(self, *trains: Pulse):
        if not trains:
            raise ValueError("PulseTrains needs one pulse train per joint")
        object.__setattr__(self, "trains", tuple(trains))

    def __getattr__(self, name: str):
        if name.startswith("r") and name[1:].isdigit() and 1 <= int(name[1:]) <= len(self.trains):
            return self.trains[int(name[1:]) - 1]
        raise AttributeError(name)

    @property
    def n(self) -> int:
        return len(self.trains)

    def signals(self, t) -> dict:
        return {"r": ca.vertcat(*(p(t) for p in self.trains))}

    def pulse_trains(self) -> tuple:
        return tuple((f"r{i + 1}", p) for i, p in enumerate(self.trains))

    def time_scales(self) -> list:
        return [(f"{name}.{field}", s, what) for name, p in self.pulse_trains() for field, s, what in p.time_scales()]


# -- task space and force (paper V.B, V.C) ----------------------------------------------------
@dataclass(frozen=True)
class Circle:
    """End-effector path x_d(t) = center + radius (cos phi u + sin phi v), phi = phase + 2 pi t / period
    (counter-clockwise seen from the plane's normal u x v; a negative period runs clockwise).  A
    center of 2 entries is a planar robot's path (u, v = x, y); one of 3 entries a spatial robot's,
    in the plane through it parallel to `plane` (u, v its two axes: "xy" horizontal, "xz", "yz").
    signals: x_d, xd_d, xdd_d (task space, as many entries as the center)."""

    center: tuple = (0.9, 0.3)
    radius: float = 0.2
    period: float = 5.0
    phase: float = 0.0
    plane: str = "xy"
    parametric = True

    def __post_init__(self):
        if len(self.center) not in (2, 3):
            raise ValueError(f"center: must have 2 entries (planar) or 3 (spatial), got {len(self.center)}")
        if self.plane not in ("xy", "xz", "yz"):
            raise ValueError(f"plane: must be xy, xz or yz, got {self.plane!r}")
        if len(self.center) == 2 and self.plane != "xy":
            raise ValueError(f"plane: a circle with a 2-entry center lies in the x-y plane, got {self.plane!r}")

    def signals(self, t) -> dict:
        w = 2 * np.pi / self.period
        phi = self.phase + w * t
        c, s = ca.cos(phi), ca.sin(phi)
        r = self.radius
        E = np.eye(len(self.center))
        u, v = (ca.DM(E[:, "xyz".index(a)]) for a in self.plane)
        return {"x_d": as_ca(self.center) + r * (c * u + s * v), "xd_d": r * w * (-s * u + c * v),
                "xdd_d": -r * w**2 * (c * u + s * v)}

    def time_scales(self) -> list:
        return [("period", abs(self.period), "period")]


@dataclass(frozen=True)
class ForceStep:
    """From `time` on, the desired force is `value`."""

    time: float
    value: float
    parametric = True


@dataclass(frozen=True)
class ForceRamp:
    """From `start` to `end` the desired force goes linearly from its level at `start` to `value`."""

    start: float
    end: float
    value: float
    parametric = True


@dataclass(frozen=True)
class ForceSine:
    """From `start` to `end`, the level at `start` plus amplitude sin^2(pi (t - start) / period):
    an oscillation between the level and level + amplitude, of period `period`, that leaves and
    (after a whole number of half periods) rejoins the level with zero slope -- so x_d stays C^1,
    s does not jump, and the oscillation excites the mass term persistently."""

    start: float
    end: float
    amplitude: float
    period: float
    parametric = True

    def level_after(self, level, sin=math.sin):
        """The level at `end` (sin: ca.sin on symbols, the fields of a twin in the compiled loop)."""
        return level + self.amplitude * sin(math.pi * (self.end - self.start) / self.period) ** 2


@dataclass(frozen=True)
class ForceProfile:
    """Desired contact force f_d(t): `initial`, then the steps, ramps and sines in time order (they
    may not overlap).  signals: f_d, fd_d, fdd_d (derivatives inside the ramps and sines; the
    impulses of a step or of a ramp's corners are left out), and y_d, the desired end-effector
    height along the free axis (for the arm on a wall), when given."""

    initial: float = 0.0
    segments: tuple = ()
    y_d: float | None = None
    parametric = True        # levels, times and periods may be symbols (rrarm.sim.twin)

    def __post_init__(self):
        last = -math.inf
        for seg in self.segments:
            t0, t1 = (seg.time, seg.time) if isinstance(seg, ForceStep) else (seg.start, seg.end)
            if t0 < last:
                raise ValueError(f"force profile segments overlap or are out of order at t = {t0:g} s")
            if not isinstance(seg, ForceStep) and not t1 > t0:
                raise ValueError(f"a force {type(seg).__name__.removeprefix('Force').lower()} must end after it "
                                 f"starts, got {t0:g} -> {t1:g} s")
            if isinstance(seg, ForceSine) and not seg.period > 0:
                raise ValueError(f"force sine period must be positive, got {seg.period:g}")
            last = t1

    def time_scales(self) -> list:
        return [(f"segments.{i}.period", seg.period, "period") for i, seg in enumerate(self.segments)
                if isinstance(seg, ForceSine)]

    @property
    def peaks(self) -> tuple:
        """(sup |f_d|, sup |fd_d|, sup |fdd_d|) over all t: the levels the steps and ramps reach and a
        sine's level + [0, amplitude]; a ramp's slope and a sine's A w / 2; a sine's A w^2 / 2
        (w = 2 pi / period).  The bound rrarm-verify reads (rrarm.sim.reference_specs)."""
        level = self.initial
        f, fd, fdd = [abs(level)], [0.0], [0.0]
        for seg in self.segments:
            if isinstance(seg, ForceStep):
                level = seg.value
            elif isinstance(seg, ForceRamp):
                fd.append(abs(seg.value - level) / (seg.end - seg.start))
                level = seg.value
            else:
                w = 2 * math.pi / seg.period
                f.append(abs(level + seg.amplitude))
                fd.append(abs(seg.amplitude) / 2 * w)
                fdd.append(abs(seg.amplitude) / 2 * w**2)
                level = seg.level_after(level)
            f.append(abs(level))
        return max(f), max(fd), max(fdd)

    def desired_steps(self) -> tuple:
        """The times at which f_d jumps: the steps to a new level (ramps and sines are continuous).
        A "settled" metric starts after the last of them (rrarm.analysis.metrics)."""
        out, level = [], self.initial
        for seg in self.segments:
            if isinstance(seg, ForceStep):
                if seg.value != level:
                    out.append(float(seg.time))
                level = seg.value
            else:
                level = seg.value if isinstance(seg, ForceRamp) else seg.level_after(level)
        return tuple(out)

    def signals(self, t) -> dict:
        f, fd, fdd = self.initial + 0 * t, 0 * t, 0 * t
        level = self.initial
        for seg in self.segments:
            if isinstance(seg, ForceStep):
                f = ca.if_else(t >= seg.time, seg.value, f)
                level = seg.value
                continue
            inside = ca.logic_and(t >= seg.start, t < seg.end)
            if isinstance(seg, ForceRamp):
                slope = (seg.value - level) / (seg.end - seg.start)
                f = ca.if_else(t >= seg.end, seg.value, ca.if_else(inside, level + slope * (t - seg.start), f))
                fd = ca.if_else(inside, slope, fd)
                level = seg.value
            else:
                # level + A sin^2(w/2 (t - start)) = level + A/2 (1 - cos(w (t - start))), w = 2 pi / period
                w = 2 * np.pi / seg.period
                ph = w * (t - seg.start)
                after = seg.level_after(level, ca.sin)
                f = ca.if_else(t >= seg.end, after, ca.if_else(inside, level + seg.amplitude / 2 * (1 - ca.cos(ph)), f))
                fd = ca.if_else(inside, seg.amplitude / 2 * w * ca.sin(ph), fd)
                fdd = ca.if_else(inside, seg.amplitude / 2 * w**2 * ca.cos(ph), fdd)
                level = after
        out = {"f_d": f, "fd_d": fd, "fdd_d": fdd}
        if self.y_d is not None:
            out["y_d"] = self.y_d + 0 * t
        return out


def sample_signals(reference, t) -> dict:
    """Every signal of any reference (q_d, qd_d, qdd_d, ...) at the times t (numbers), as arrays of
    shape (len(t), size): its signals(t) made one CasADi Function and mapped over the times
    (as rrarm.model.workspace.sample_path does for a task path), so a measurement script or a plot
    gets the closed loop's own expressions without a Python call per time."""
    t = np.asarray(t, float).ravel()
    ts = ca.SX.sym("t")
    signals = reference.signals(ts)
    f = ca.Function("reference_signals", [ts], [ca.densify(ca.vec(v)) for v in signals.values()])
    outs = f.map(len(t))(t[None, :])
    outs = outs if isinstance(outs, (list, tuple)) else [outs]
    return {k: np.array(v).T for k, v in zip(signals, outs)}
