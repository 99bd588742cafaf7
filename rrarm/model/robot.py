"""A robot over its generated folder: everything it knows (n, joint types, parameter names and
defaults, theta, base parameters, which functions exist) comes from the manifest.

    robot = rrarm.Robot.load("planar3", m3=3.0)      # shipped name, folder or derived description
    robot.H(q) -> (n, n)   robot.Y(q, qd, qrd, qrdd) -> (n, len(theta))   robot.H_batch(Q) -> (N, n, n)

    H(q) qdd + C(q, qd) qd + D qd + G(q) = tau                                 (paper eq. 5)
    Y(q, qd, qrd, qrdd) theta = H qrdd + C qrd + G                             (paper eq. 21)

Every method takes and returns float numpy arrays and calls the compiled C directly (the robot's
native binding, rrarm/model/native.py); each has a ``*_batch`` twin over N states stacked along a
leading axis.  Bad input raises ValueError naming the argument.
"""
from __future__ import annotations

import math

import numpy as np

from rrarm.model.generated import DEFAULT_ROBOT, manifest, robot_folder
from rrarm.model.native import native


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


class Robot:
    """A serial robot with its physical parameters.  ``Robot.load(robot, **params)``."""

    def __init__(self, robot=DEFAULT_ROBOT, **params):
        self.folder = robot_folder(robot)
        self.manifest = info = manifest(self.folder)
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
        self._fn = native(self.folder)
        self._install_functions()

    @classmethod
    def load(cls, robot=DEFAULT_ROBOT, **params) -> "Robot":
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
        """The same robot with some parameters changed."""
        return Robot(self.folder, **{**self.parameters, **params})

    def payload_parameters(self, mass: float) -> dict[str, float]:
        """The parameters after a point mass is grasped at the tip of the last link (payload)."""
        return with_payload(self.parameters, self.n, mass)

    def with_payload(self, mass: float) -> "Robot":
        return Robot(self.folder, **self.payload_parameters(mass))

    def has(self, function: str) -> bool:
        """Whether the robot has a generated function (e.g. 'Mx': operational space, 2 revolute links)."""
        return self.manifest["prefix"] + function in self.manifest["functions"]

    # -- the generated functions, bound to p -------------------------------------------------
    def _install_functions(self) -> None:
        """Bind every generated function whose input p is this robot's parameters, as a method
        of the instance (single and batch); the regressor family is wrapped below."""
        prefix = self.manifest["prefix"]
        for full in self.manifest["functions"]:
            short = full.removeprefix(prefix)
            if short in _METHODS or hasattr(type(self), short) or short.endswith("_sc"):
                continue              # _sc: trig-free twins, used inside the batch calls only
            for suffix in ("", "_batch"):
                setattr(self, short + suffix, self._bind(short + suffix))

    def _bind(self, name: str):
        # Looked up per call: the binding compiles a function on its first use (rrarm/model/native.py).
        fns, p = self._fn, self._p
        return lambda *args: getattr(fns, name)(*args, p)

    def H(self, q):
        """H : (n, n) joint-space inertia at q (n,)."""
        return self._fn.H(q, self._p)

    def C(self, q, qd):
        """C : (n, n) Coriolis/centripetal matrix (Christoffel form; Hdot - 2C is skew)."""
        return self._fn.C(q, qd, self._p)

    def G(self, q):
        """G : (n,) gravity torque."""
        return self._fn.G(q, self._p)

    @property
    def D(self) -> np.ndarray:
        """D : (n, n) viscous friction diag(d)."""
        return self._fn.D(self._p)

    def forward_dynamics(self, q, qd, tau):
        """qdd : (n,) = H^-1 (tau - C qd - D qd - G), by an LDL^T solve."""
        return self._fn.forward_dynamics(q, qd, tau, self._p)

    def inverse_dynamics(self, q, qd, qdd):
        """tau : (n,) = H qdd + C qd + D qd + G."""
        return self._fn.inverse_dynamics(q, qd, qdd, self._p)

    def Y(self, q, qd, qrd, qrdd):
        """Y : (n, len(theta)) with Y theta = H qrdd + C qrd + G."""
        return self._fn.Y(q, qd, qrd, qrdd, self._p)

    def Y_friction(self, q, qd, qrd, qrdd):
        """Y : (n, len(theta) + n) with Y theta_friction = H qrdd + C qrd + G + D qrd."""
        return self._fn.Y_friction(q, qd, qrd, qrdd, self._p)

    def Y_b(self, q, qd, qrd, qrdd):
        """Y_b : (n, len(theta_b)) base regressor, full column rank: Y_b theta_b = Y theta."""
        return self._fn.Y_b(q, qd, qrd, qrdd, self._p)

    @property
    def theta(self) -> np.ndarray:
        """theta : the regressor's parameters for this robot's physical parameters."""
        return self._fn.theta(self._p)

    @property
    def theta_friction(self) -> np.ndarray:
        """theta followed by d1..dn."""
        return self._fn.theta_friction(self._p)

    @property
    def theta_b(self) -> np.ndarray:
        """The base (identifiable) parameters, manifest['theta_b']."""
        return self._fn.theta_b(self._p)

    def fk(self, q):
        """x : tip position, (2,) in the plane (planar robots) or (3,) in the base frame (spatial)."""
        return self._fn.fk(q, self._p)

    def J(self, q):
        """J : (2, n) tip Jacobian dx/dq; spatial robots (6, n), [linear; angular] in the base frame."""
        return self._fn.J(q, self._p)

    def Jdot(self, q, qd):
        """Jdot : (2, n) time derivative of J along qd."""
        return self._fn.Jdot(q, qd, self._p)

    # -- batched forms: N states in one call, leading axis N --------------------------------
    def H_batch(self, q):
        return self._fn.H_batch(q, self._p)

    def C_batch(self, q, qd):
        return self._fn.C_batch(q, qd, self._p)

    def G_batch(self, q):
        return self._fn.G_batch(q, self._p)

    def forward_dynamics_batch(self, q, qd, tau):
        return self._fn.forward_dynamics_batch(q, qd, tau, self._p)

    def inverse_dynamics_batch(self, q, qd, qdd):
        return self._fn.inverse_dynamics_batch(q, qd, qdd, self._p)

    def Y_batch(self, q, qd, qrd, qrdd):
        return self._fn.Y_batch(q, qd, qrd, qrdd, self._p)

    def Y_friction_batch(self, q, qd, qrd, qrdd):
        return self._fn.Y_friction_batch(q, qd, qrd, qrdd, self._p)

    def Y_b_batch(self, q, qd, qrd, qrdd):
        return self._fn.Y_b_batch(q, qd, qrd, qrdd, self._p)

    def fk_batch(self, q):
        return self._fn.fk_batch(q, self._p)

    def J_batch(self, q):
        return self._fn.J_batch(q, self._p)

    def Jdot_batch(self, q, qd):
        return self._fn.Jdot_batch(q, qd, self._p)


# Methods written out above (with docstrings); _install_functions binds the rest (Mx, Vx, ...).
_METHODS = {"H", "C", "G", "D", "forward_dynamics", "inverse_dynamics", "Y", "Y_friction", "Y_b", "theta",
            "theta_friction", "theta_b", "fk", "J", "Jdot"}
