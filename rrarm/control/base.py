"""The controller protocol (docs/design.md §5) and what the laws share (the registry of entries is rrarm.control.registry).

A controller is pure: ``law(t, q, qd, xc, ref) -> (tau, xc_dot)`` written once with CasADi
operations, so the same body builds the compiled closed loop (SX) and gives a quick numeric
check (DM / numpy).  Its internal states xc (theta_hat, PID integrators and filters, reference
model states) are integrated by the simulator.
"""
from __future__ import annotations

from typing import ClassVar, Protocol

import casadi as ca
import numpy as np


class Controller(Protocol):
    name: ClassVar[str]
    n_states: int

    def initial_state(self) -> np.ndarray: ...
    def state_names(self) -> list[str]: ...
    def law(self, t, q, qd, xc, ref) -> tuple: ...
    def desired(self, t, xc, ref) -> dict: ...


# -- numbers or symbols: one law body for both -------------------------------------------------
# The simulator compiles one closed loop per *structure* and passes every number (gains, the
# belief's parameters, reference amplitudes) in as an input (rrarm.sim.twin): it builds the law
# from a twin of the controller whose float and array fields are CasADi symbols.  A class opts in
# with ``parametric = True``; its law must then read its numbers through `as_ca` (never
# ca.DM(...), float(...), numpy, or a Python `if` on a number).  A class without it keeps its
# numbers baked into the compiled code, and they go into the cache key.
def as_ca(value):
    """A gain, vector or tuple of numbers as a CasADi matrix: SX / MX / DM pass through (a
    symbolic twin's field), a tuple of numbers or symbols becomes a column, numbers a DM."""
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        return value
    if isinstance(value, (tuple, list)) and any(isinstance(v, (ca.SX, ca.MX)) for v in value):
        return ca.vertcat(*value)
    return ca.DM(np.asarray(value, dtype=float))


class SymbolicRobot:
    """The twin of a controller's belief (a Robot): the same robot (folder, n, names, manifest), its
    parameter vector p a CasADi symbol.  What a law reads of its model: folder, name, n,
    parameter_names, theta_names, manifest (the task coordinates), p."""

    symbolic = True

    def __init__(self, robot, p):
        self.folder, self.name, self.n = robot.folder, robot.name, robot.n
        self.parameter_names, self.theta_names = robot.parameter_names, robot.theta_names
        self.theta_friction_names = robot.theta_friction_names
        self.manifest = robot.manifest
        self.p = p

    def has(self, function: str) -> bool:
        from rrarm.model.generated import manifest
        info = manifest(self.folder)
        return info["prefix"] + function in info["functions"]


def unchecked(cls, **fields):
    """An instance of the frozen dataclass cls with these fields, without its __post_init__ checks:
    a law built inside another's twin (its fields symbols, which the checks of numbers refuse)."""
    obj = object.__new__(cls)
    for name, value in fields.items():
        object.__setattr__(obj, name, value)
    return obj


def gain_matrix(value, n: int, name: str, robot: str | None = None) -> np.ndarray:
    """A gain given as a scalar (value * I), a length-n list (diagonal) or an n x n matrix; `robot`
    (a name) goes into the error: the size comes from that robot (its joints, or its theta)."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        out = float(a) * np.eye(n)
    elif a.shape == (n,):
        out = np.diag(a)
    elif a.shape == (n, n):
        out = a
    else:
        where = f" for robot {robot}" if robot else ""
        raise ValueError(f"{name} must be a scalar, a length-{n} list or a {n}x{n} matrix{where}, got shape {a.shape}")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite")
    return out


class ModelBelief:
    """Mixin of the laws with a ``model`` (the controller's belief: a Robot, or ArmParameters for
    rr), kept apart from the plant's truth: the robot it stands for, its n, and the check that
    joint gains are n x n."""

    @property
    def robot(self):
        if isinstance(self.model, SymbolicRobot):      # inside the compiled loop (rrarm.sim.twin)
            return self.model
        from rrarm.model.arm import as_robot
        return as_robot(self.model)

    @property
    def n(self) -> int:
        return self.robot.n

    def _check_joint_gains(self, *names: str) -> None:
        n = self.robot.n
        for key in names:
            check_shape(key, getattr(self, key), (n, n), self.robot)


def check_shape(name: str, value, shape: tuple, robot) -> None:
    """ValueError naming the field when a gain or initial state does not fit the robot."""
    if np.shape(value) != shape:
        size = "x".join(map(str, shape))
        raise ValueError(f"{name} must be {size} for robot {robot.name}, got shape {np.shape(value)}")


def robot_functions(robot):
    """The robot's generated SX Functions (rrarm.model.symbolic), inlined into the closed loop."""
    from rrarm.model.symbolic import functions
    return functions(robot.folder)


def no_states():
    return ca.DM.zeros(0, 1)


class Stateless:
    """Mixin for laws without internal states (PD, computed torque)."""

    n_states: ClassVar[int] = 0

    def initial_state(self):
        return np.zeros(0)

    def state_names(self):
        return []


def trajectory_desired(t, xc, ref) -> dict:
    """desired() for controllers that track the reference's q_d, qd_d, qdd_d directly."""
    return {k: ref[k] for k in ("q_d", "qd_d", "qdd_d") if k in ref}
