"""A robot over its generated folder: everything it knows (n, joint types, parameter names and
defaults, theta, base parameters, which functions exist) comes from the manifest.

    robot = rrarm.Robot.load("planar3", m3=3.0)      # shipped name, folder or derived description
    robot.H(q) -> (n, n)   robot.Y(q, qd, qrd, qrdd) -> (n, len(theta))   robot.H_batch(Q) -> (N, n, n)

    H(q) qdd + C(q, qd) qd + D qd + G(q) = tau                                 (paper eq. 5)
    Y(q, qd, qrd, qrdd) theta = H qrdd + C qrd + G                             (paper eq. 21)

Every method takes and returns float numpy arrays and calls the compiled C directly (the robot's
native binding, rrarm/model/native.py); each has a ``*_batch`` twin over N states stacked along a
leading axis (rrarm/model/robot_functions.py declares them all).  Bad input raises ValueError
naming the argument; physical parameters that no rigid body has (rrarm/model/physical.py) raise
PhysicalParameterError, a ValueError naming the link and its parameters.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rrarm.model.generated import verified_manifest
from rrarm.model.locate import RobotRef, resolve, shipped_folder
from rrarm.model.native import native
from rrarm.model.physical import PhysicalParameterError, check_physical  # noqa: F401 -- re-exported
from rrarm.model.robot_functions import GeneratedFunctions, MissingFunctionError  # noqa: F401 -- re-exported


def _number(name: str, value, constraint: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if constraint == "positive" and value <= 0:
        raise ValueError(f"{name} must be positive, got {value}")
    if constraint == "nonnegative" and value < 0:
        raise ValueError(f"{name} must be non-negative, got {value}")
    return float(value)


def with_payload(params: dict, n: int, mass: float) -> dict[str, float]:
    """The physical parameters (by name) after a point mass is grasped at the tip of link n: its
    mass, centre of mass and inertia change (parallel-axis theorem about the new centre of mass).
    Planar robots: the tip at L_n along the link; spatial ones (m_n, cx_n.., Ixx_n..): the origin
    of link n's frame (_spatial_payload)."""
    mass = _number("payload mass", mass, "nonnegative")
    if f"cx{n}" in params:
        return _spatial_payload(params, n, mass)
    m0, lc0, I0, L = (float(params[f"{key}{n}"]) for key in ("m", "lc", "I", "L"))
    m = m0 + mass
    lc = (m0 * lc0 + mass * L) / m
    inertia = I0 + m0 * (lc - lc0) ** 2 + mass * (L - lc) ** 2
    return {**params, f"m{n}": m, f"lc{n}": lc, f"I{n}": inertia}


_INERTIA = ("xx", "xy", "xz", "yy", "yz", "zz")


def _spatial_payload(params: dict, n: int, mass: float) -> dict[str, float]:
    """A spatial robot (manifest 'payload': the point mass sits at the origin of link n's frame,
    the tip frame): m = m0 + mass, c = m0 c0 / m, and about the new centre of mass
    I = I0 + m0 (|r0|^2 E - r0 r0^T) + mass (|rp|^2 E - rp rp^T), r0 = c0 - c, rp = -c."""
    m0 = float(params[f"m{n}"])
    c0 = np.array([float(params[f"c{a}{n}"]) for a in "xyz"])
    I0 = np.empty((3, 3))
    for k, (i, j) in zip(_INERTIA, ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        I0[i, j] = I0[j, i] = float(params[f"I{k}{n}"])
    m = m0 + mass
    c = m0 * c0 / m
    r0, rp = c0 - c, -c
    inertia = I0 + m0 * (r0 @ r0 * np.eye(3) - np.outer(r0, r0)) + mass * (rp @ rp * np.eye(3) - np.outer(rp, rp))
    out = {**params, f"m{n}": m, **{f"c{a}{n}": float(v) for a, v in zip("xyz", c)}}
    out.update({f"I{k}{n}": float(inertia[i, j]) for k, (i, j)
                in zip(_INERTIA, ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)))})
    return out


class Robot(GeneratedFunctions):
    """A serial robot with its physical parameters: ``Robot.load(robot, **params)``.

    robot: a robot reference (docs/design.md §4, rrarm.model.locate) -- a shipped name ('rr',
    'planar3', 'puma560', ...), a generated folder (`./my_arm`, an rrarm-derive --out folder), or
    a description file derived by rrarm-derive (`my_arm.yaml`, `arm.urdf`); a relative path is
    taken from the current folder.  None: the paper's arm rr.
    params: physical parameters by robot.parameter_names, overriding the manifest's defaults.

    Raises GeneratedCodeError (the reference names no usable folder: what was tried and what to
    run), ValueError for an unknown parameter or a value of the wrong sign, PhysicalParameterError
    (a ValueError) when a link's mass or inertia is not physical.  The generated functions
    (H, C, G, D, Y, ..., and those only some robots have: pose, task_x, Mx, ...) are methods,
    rrarm/model/robot_functions.py."""

    def __init__(self, robot=None, **params):
        if robot is None:
            ref = RobotRef(shipped_folder(), "shipped", "rr")
        elif isinstance(robot, RobotRef):
            ref = robot
        else:
            ref = resolve(robot, base=Path.cwd())
        self.ref: RobotRef = ref          # how the robot was named (its errors say what to run for that)
        self.folder: Path = ref.folder
        self.manifest = info = verified_manifest(ref)
        self.name: str = info["robot"]
        self.n: int = int(info["n"])
        self.joint_types: tuple[str, ...] = tuple(info["joint_types"])
        self.parameter_names: tuple[str, ...] = tuple(info["parameters"])
        self.theta_names: tuple[str, ...] = tuple(info["theta_names"])
        self.theta_friction_names: tuple[str, ...] = tuple(info["theta_friction_names"])
        self.defaults: dict[str, float] = dict(info["defaults"])
        unknown = sorted(set(params) - set(self.parameter_names))
        if unknown:
            raise ValueError(f"unknown parameter {unknown[0]!r} of robot {self.name} "
                             f"(known: {' '.join(self.parameter_names)})")
        values = {**self.defaults, **params}
        constraints = info["parameter_constraints"]
        self._p = np.array([_number(k, values[k], constraints[k]) for k in self.parameter_names])
        self._p.flags.writeable = False
        check_physical(info, dict(zip(self.parameter_names, self._p)))
        self._fn = native(self.folder)

    @classmethod
    def load(cls, robot=None, **params) -> "Robot":
        """The robot named by ``robot`` (a shipped name, a generated folder or a derived
        description file; relative paths from the current folder; None: rr) with the physical
        parameters ``params`` (by name, overriding its defaults).  Raises GeneratedCodeError when
        nothing usable is found (the message says where it looked and what to run), ValueError for
        an unknown parameter, a value of the wrong sign or a non-physical link
        (PhysicalParameterError: 'link 6 (Ixx6 ... Izz6): inertia not positive semi-definite ...').

            Robot.load("planar3", m3=3.0);  Robot.load("./my_arm");  Robot.load("my_arm.yaml")
        """
        return cls(robot, **params)

    def __repr__(self) -> str:
        values = ", ".join(f"{k}={v:g}" for k, v in zip(self.parameter_names, self._p))
        return f"Robot.load({self.name!r}, {values})"

    @property
    def p(self) -> np.ndarray:
        """Physical parameters in the order of parameter_names (a copy)."""
        return self._p.copy()

    @property
    def parameters(self) -> dict[str, float]:
        """Physical parameters by name."""
        return dict(zip(self.parameter_names, map(float, self._p)))

    def with_parameters(self, **params) -> "Robot":
        """The same robot with some parameters changed (checked like Robot.load's)."""
        return Robot(self.ref, **{**self.parameters, **params})

    def payload_parameters(self, mass: float) -> dict[str, float]:
        """The parameters after a point mass is grasped at the tip of the last link (payload)."""
        return with_payload(self.parameters, self.n, mass)

    def with_payload(self, mass: float) -> "Robot":
        return Robot(self.ref, **self.payload_parameters(mass))

    def has(self, function: str) -> bool:
        """Whether the robot has a generated function (e.g. 'pose': spatial robots; 'Mx': operational
        space, 2 revolute links)."""
        return self.manifest["prefix"] + function in self.manifest["functions"]
