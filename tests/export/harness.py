"""A harness of its own for an exported controller: the C library (built here with gcc and the
strict flags, loaded through the export's own ctypes wrapper rrarm_ctrl.py) stepped once per
control period against a plant integrated by NumPy RK4 from rrarm.Robot's per-call functions (the
wall's contact force and the mass on a spring typed out here), with the sensor path of
docs/sampled.md applied here (the delay line, tests/sampled/np_sampled.py's noise, encoder
quantisation) -- rrarm.simulate is not involved.
"""
from __future__ import annotations

import hashlib
import importlib.util
import math
from pathlib import Path

import numpy as np

from rrarm.model import ccompile
from tests.sampled.np_sampled import normal

STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
FLAGS = ("-O1", "-fPIC", "-shared", *STRICT)


def build(files: dict, folder: Path):
    """Write the export's files into folder, build the shared library once per content (the compile
    cache), and return the export's Controller class bound to it."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    sources = {k: v for k, v in files.items() if k.endswith((".c", ".h")) and k != "example.c"}
    digest = hashlib.sha256(repr(sorted(sources.items())).encode() + repr(FLAGS).encode()).hexdigest()
    lib = ccompile.cached_library("export_test", digest[:24], "libctrl.so", digest, written=sources, flags=FLAGS)
    spec = importlib.util.spec_from_file_location(f"rrarm_ctrl_{digest[:12]}", folder / "rrarm_ctrl.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, str(lib)


class ArmModel:
    """x = (q, qd), xdot = (qd, forward_dynamics(q, qd, tau + J^T F_wall)) of a rrarm.Robot."""

    def __init__(self, robot, q0, qd0, wall=None):
        self.robot, self.n, self.wall = robot, robot.n, wall
        self.x0 = np.concatenate([q0, qd0])

    def f(self, x, tau):
        q, qd = x[:self.n], x[self.n:]
        if self.wall is not None:                         # a spring beyond x = wall_x pushes the tip back
            wall_x, k_e = self.wall
            F = np.array([-k_e * max(0.0, self.robot.fk(q)[0] - wall_x), 0.0])
            tau = tau + self.robot.J(q).T @ F
        return np.concatenate([qd, self.robot.forward_dynamics(q, qd, tau)])

    def measured(self, x):
        return np.zeros(0)


class MassSpring:
    """m xdd + k_e x = f on a padded second axis (x, 0, xd, 0); measured f_e = k_e x, fd_e = k_e xd."""

    n = 2

    def __init__(self, m, k_e, x0, xd0):
        self.m, self.k_e, self.x0 = m, k_e, np.array([x0, 0.0, xd0, 0.0])

    def f(self, x, tau):
        return np.array([x[2], 0.0, (tau[0] - self.k_e * x[0]) / self.m, 0.0])

    def measured(self, x):
        return np.array([self.k_e * x[0], self.k_e * x[2]])


def run(controller, model, t_final, dt, output_dt, rate, delay, noise_q, noise_qd, resolution, seed,
        reads_measured=False, signals=None):
    """The stored samples (t, q, qd, tau, xc) of the exported controller on the model; signals(t):
    the reference's signals the step takes (an export without its reference generator)."""
    n = model.n
    m, per_sample = round(1.0 / rate / dt), round(output_dt * rate)
    periods = round(t_final * rate)

    def measure(x, k):
        q = x[:n] + noise_q * np.array([normal(seed, 2 * n * k + c) for c in range(n)])
        qd = x[n:] + noise_qd * np.array([normal(seed, 2 * n * k + n + c) for c in range(n)])
        q = np.floor(q / resolution + 0.5) * resolution
        return q, qd, model.measured(x)

    x = model.x0.copy()
    line = [measure(x, 0)] * (delay + 1)
    out = {"t": [], "q": [], "qd": [], "tau": [], "xc": []}
    for k in range(periods + 1):
        t = k * m * dt
        q, qd, meas = line[0]
        xc = controller.states()
        inputs = [*(signals(t) if signals is not None else []), *([meas] if reads_measured else [])]
        tau = np.array(controller.step(t, q, qd, *inputs))
        if k % per_sample == 0:
            for key, v in (("t", t), ("q", x[:n]), ("qd", x[n:]), ("tau", tau), ("xc", xc)):
                out[key].append(v)
        if k == periods:
            break
        for _ in range(m):
            k1 = model.f(x, tau)
            k2 = model.f(x + dt / 2 * k1, tau)
            k3 = model.f(x + dt / 2 * k2, tau)
            k4 = model.f(x + dt * k3, tau)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        line = line[1:] + [measure(x, k + 1)]
    return {k: np.array(v) for k, v in out.items()}


def revolute_resolution(counts: float) -> float:
    return 2 * math.pi / counts
