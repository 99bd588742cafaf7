"""Plants: the true system a controller acts on.  The plant's parameters are an input of the
compiled closed loop (not baked in), so a payload grasped mid-run changes them without a rebuild."""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from rrarm.model.arm import ArmParameters
from rrarm.model.symbolic import functions


class JointStates:
    """Plants whose state is x = (q1, q2, qd1, qd2), measured directly."""

    n_states = 4

    def initial_state(self) -> np.ndarray:
        return np.array([*self.q0, *self.qd0], float)

    @staticmethod
    def outputs(x):
        """(q, qd) measured by the controller."""
        return x[0:2], x[2:4]


@dataclass(frozen=True)
class ArmPlant(JointStates):
    """The RR arm, state x = (q, qd):  xdot = (qd, H^-1 (tau - C qd - D qd - G))   (eq. 5)."""

    params: ArmParameters = field(default_factory=ArmParameters)
    q0: tuple = (0.0, 0.0)
    qd0: tuple = (0.0, 0.0)
    kind = "rr_arm"

    def parameter_vector(self) -> np.ndarray:
        return self.params.vector()

    @staticmethod
    def dynamics(x, tau, p):
        q, qd = x[0:2], x[2:4]
        return ca.vertcat(qd, functions().forward_dynamics(q, qd, tau, p))


@dataclass(frozen=True)
class LinearPlant(JointStates):
    """Two decoupled copies of G_p = b / (s^2 + a1 s + a0) (eq. 25: a1 = 3, a0 = 25, b = 1), one per
    joint, in companion form x_i = (y_i, ydot_i).  p = (a1, a0, b) per joint."""

    a1: float = 3.0
    a0: float = 25.0
    b: float = 1.0
    q0: tuple = (0.0, 0.0)
    qd0: tuple = (0.0, 0.0)
    kind = "linear"

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.a1, self.a0, self.b] * 2, float)

    @staticmethod
    def dynamics(x, u, p):
        q, qd = x[0:2], x[2:4]
        a1, a0, b = ca.vertcat(p[0], p[3]), ca.vertcat(p[1], p[4]), ca.vertcat(p[2], p[5])
        return ca.vertcat(qd, -a1 * qd - a0 * q + b * u)


@dataclass(frozen=True)
class MassSpringPlant(JointStates):
    """The 1-DOF force-control model of eq. 16, m xdd + k_e x = f (Table I): a mass m on a spring
    of stiffness k_e, x from the spring's rest position; contact force f_e = k_e x.

    The simulator's plants have two axes, so the state is padded with an inert second axis:
    x = (x, 0, xdot, 0), outputs q = (x, 0), qd = (xdot, 0), and the second entry of the input
    (the controller sets it to 0) is ignored.  p = (m, k_e)."""

    m: float = 1.0
    k_e: float = 1000.0
    x0: float = 0.0
    xd0: float = 0.0
    kind = "mass_spring"

    def __post_init__(self):
        for key in ("m", "k_e"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be positive, got {getattr(self, key)}")

    def initial_state(self) -> np.ndarray:
        return np.array([self.x0, 0.0, self.xd0, 0.0], float)

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.m, self.k_e], float)

    @staticmethod
    def dynamics(x, f, p):
        m, k_e = p[0], p[1]
        return ca.vertcat(x[2], 0, (f[0] - k_e * x[0]) / m, 0)

    def logged(self, x) -> dict:
        """f_e : the contact force k_e x (the plant's true k_e)."""
        return {"f_e": self.k_e * x[0]}

    def measured(self, x) -> dict:
        """What a force sensor gives the controller (beside q, qd): the contact force f_e = k_e x and
        its rate fd_e = k_e xdot.  Used by the force law that knows neither m nor k_e."""
        return {"f_e": self.k_e * x[0], "fd_e": self.k_e * x[2]}


@dataclass(frozen=True)
class ArmOnWallPlant(JointStates):
    """The RR arm with a wall at x = wall_x: a spring of stiffness k_e along the x axis that pushes
    the tip back when it is beyond the wall (unilateral, frictionless):

        F_env = (-k_e (x - wall_x)^+, 0),   H qdd + C qd + D qd + G = tau + J^T F_env

    State, outputs and p as ArmPlant (p = the arm's 11 parameters, so payload events apply);
    wall_x and k_e are fixed.  The contact force on the wall is f_e = k_e (x - wall_x)^+."""

    params: ArmParameters = field(default_factory=ArmParameters)
    q0: tuple = (0.0, 0.0)
    qd0: tuple = (0.0, 0.0)
    wall_x: float = 1.0
    k_e: float = 5000.0
    kind = "rr_arm_wall"

    def __post_init__(self):
        if not self.k_e > 0:
            raise ValueError(f"k_e must be positive, got {self.k_e}")

    def parameter_vector(self) -> np.ndarray:
        return self.params.vector()

    def contact_force(self, q, p):
        """f_e = k_e (x - wall_x)^+ at the tip position of q (lengths from p)."""
        return self.k_e * ca.fmax(0, functions().fk(q, p)[0] - self.wall_x)

    def dynamics(self, x, tau, p):
        q, qd = x[0:2], x[2:4]
        F_env = ca.vertcat(-self.contact_force(q, p), 0)
        tau_total = tau + ca.mtimes(functions().J(q, p).T, F_env)
        return ca.vertcat(qd, functions().forward_dynamics(q, qd, tau_total, p))

    def logged(self, x) -> dict:
        """f_e : contact force on the wall (the lengths do not change with a payload)."""
        return {"f_e": self.contact_force(x[0:2], ca.DM(self.params.vector()))}
