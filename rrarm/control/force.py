"""Adaptive force control, paper V.C (eqs. 16-18, Table I).

The environment is a spring of stiffness k_e.  Formulation chosen here: k_e is KNOWN to the
controller and the mass is not -- Table I lists only "m xdd" as the unknown of force control.
The contact force is f_e = k_e x (x from the spring's rest position), so tracking a desired force
f_d(t) is tracking x_d = f_d / k_e, xd_d = fd_d / k_e, xdd_d = fdd_d / k_e.

1-DOF model of eq. 16 (plant mass_spring):  m xdd + k_e x = f, x = q[0] (the plant's second axis is
padding; the notation of law blocks: docs/design.md §3; K_D, lam, Gamma are 1 x 1 here, gamma = Gamma):

```law ForceControl
x_d = f_d / k_e                            # f_e = k_e x (eq. 16)
xd_d = fd_d / k_e
xdd_d = fdd_d / k_e
x_e = q[0] - x_d
xd_e = qd[0] - xd_d
s = xd_e + lam * x_e
xrdd = xdd_d - lam * xd_e
f = m_hat * xrdd + k_e * q[0] - K_D * s    # eq. 6 with Y = xrdd, theta = m
tau = stack(f, 0)
m_hat_dot = -Gamma * xrdd * s              # eq. 7
```

    error dynamics:  m sdot + K_D s = m_tilde xrdd,  m_tilde = m_hat - m
    V = 1/2 (s m s + m_tilde gamma^-1 m_tilde)                                         (eq. 17)
    Vdot = s (m_tilde xrdd - K_D s) + m_tilde gamma^-1 (-gamma xrdd s) = -s K_D s  <= 0    (eq. 18)

so (Barbalat) s -> 0, hence x -> x_d and f_e -> f_d.  m_hat converges to m only if xrdd keeps
moving (a force ramp alone gives xrdd -> 0: the estimate may stop short of m).

An arm pushing on a wall at x = x_w (plant arm_wall, F_env = (-k_e (x - x_w)^+, 0) on the tip; any
robot with square task coordinates, rrarm.control.task_space): force along the x axis, motion along
y, held at the reference's y_d, and on planar3 the last link's angle held at the controller's phi_d.

```law ForceControl if wall_x is not None
x_d = stack(wall_x + f_d / k_e, y_d)       # the tip at f_e = k_e (x - wall_x) = f_d, at height y_d
xd_d = stack(fd_d / k_e, 0)
xdd_d = stack(fdd_d / k_e, 0)
tau_x, theta_hat_dot = opspace(x_d, xd_d, xdd_d)       # the OperationalSpace law (phi_d appended there)
tau = tau_x + J(q)^T @ stack(k_e * (x(q)[0] - wall_x)^+, 0 * x(q)[1:])     # F + (k_e (x - x_w)^+, 0..)
```

    error dynamics  M_x s_x_dot + (V_x + K_D) s_x = Y_x theta_tilde, and with
    V = 1/2 (s_x^T M_x s_x + theta_tilde^T Gamma^-1 theta_tilde):  Vdot = -s_x^T K_D s_x
    (eq. 18 with m -> M_x(q); V_x cancels by the skew-symmetry of Mdot_x - 2 V_x).

Both m and k_e unknown (k_e = None, 1-DOF only), with the contact force measured (f_e, fd_e from
the plant's sensor, MassSpringPlant.measured): in force coordinates z = f_e = k_e x eq. 16 reads

    a zdd + z = f,   a = m / k_e   (eq. 16 with unit stiffness: only the ratio is unknown)

```law ForceControl if k_e is None
z_e = f_e - f_d                            # z = f_e, the measured contact force
zd_e = fd_e - fd_d
s = zd_e + lam * z_e
zrdd = fdd_d - lam * zd_e
f = a_hat * zrdd + f_e - K_D * s
tau = stack(f, 0)
a_hat_dot = -Gamma * zrdd * s
```

    V = 1/2 (a s^2 + a_tilde^2 / gamma),   Vdot = -K_D s^2                             (eq. 18)

so s -> 0 and f_e -> f_d without knowing m or k_e (certificate adaptive_force_unknown_stiffness).
Here K_D is in N per N/s and lambda in 1/s.  There is no position target: q_d is logged as NaN.

Once the tip is on the wall (f_d >= 0), f_e = k_e (x - x_w) tracks f_d.  k_e and x_w are the
controller's beliefs: when they differ from the plant's, the compensation leaves a term that theta
cannot absorb and the force settles with an error (outside the Lyapunov argument).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np

from typing import Literal

from pydantic import Field

from rrarm.model.spec_robot import default_robot
from rrarm.model.spec_types import Gain, Number
from rrarm.control import certified
from rrarm.control.base import SymbolicRobot, as_ca, gain_matrix, unchecked
from rrarm.control.opspace import OperationalSpace, TaskLawSpec, check_task_path, task_coordinates
from rrarm.control.task_space import SingularityDamping
from rrarm.control.registry import Certificate, ControllerEntry, register_controller
from rrarm.control.specs import theta0


@dataclass(frozen=True)
class ForceControl:
    k_e: float | None                # the environment stiffness the controller uses [N/m]; None: unknown
    K_D: np.ndarray                  # (1, 1) for mass_spring, (n, n) for the arm
    lam: np.ndarray                  # same shapes as K_D
    Gamma: np.ndarray                # (1, 1), or (p, p) with p = len(theta) (rr: 9)
    theta_hat0: np.ndarray           # (1,) = m_hat(0), or (p,) (rr: eq. 22)
    wall_x: float | None = None      # None: 1-DOF model of eq. 16; else the arm on a wall at x = wall_x
    model: object = None             # the arm's kinematics (Robot, or ArmParameters for rr; None: rr)
    damping: SingularityDamping = field(default_factory=SingularityDamping)
    elbow: int = 1
    phi_d: float | None = None       # the last link's angle held (robots whose task has it)
    name: ClassVar[str] = "force"
    parametric: ClassVar[bool] = True    # k_e, wall_x, gains, theta_hat0, the belief's p may be symbols

    def __post_init__(self):
        if self.k_e is None:
            if self.wall_x is not None:
                raise ValueError("k_e must be given for the arm on a wall (unknown k_e: the 1-DOF model only)")
        elif not self.k_e > 0:
            raise ValueError(f"k_e must be positive, got {self.k_e}")
        if self.wall_x is None:
            for key, shape in (("K_D", (1, 1)), ("lam", (1, 1)), ("Gamma", (1, 1)), ("theta_hat0", (1,))):
                if np.shape(getattr(self, key)) != shape:
                    raise ValueError(f"{key} must have shape {shape} for the 1-DOF model, "
                                     f"got {np.shape(getattr(self, key))}")
        else:
            self.arm                         # the operational-space law checks its shapes and the robot

    @property
    def arm(self) -> OperationalSpace | None:
        """The operational-space law used on the arm (None for the 1-DOF model)."""
        if self.wall_x is None:
            return None
        fields = dict(K_D=self.K_D, lam=self.lam, Gamma=self.Gamma, theta_hat0=self.theta_hat0, model=self.model,
                      damping=self.damping, elbow=self.elbow, phi_d=self.phi_d)
        if isinstance(self.model, SymbolicRobot):     # the twin in the compiled loop: its numbers are symbols
            return unchecked(OperationalSpace, orientation_d=None, **fields)
        return OperationalSpace(**fields)

    @property
    def n_states(self) -> int:
        return self.theta_hat0.shape[0]          # a column of symbols on the twin

    def initial_state(self):
        return np.asarray(self.theta_hat0, float)

    def state_names(self):
        if self.wall_x is None:
            return ["m_hat"] if self.k_e is not None else ["a_hat"]   # a = m / k_e
        return [f"theta_hat{i + 1}" for i in range(self.n_states)]

    def task_reference(self, ref) -> tuple:
        """(x_d, xd_d, xdd_d): the position that gives f_d on the known spring."""
        k = self.k_e
        if self.wall_x is None:
            return ref["f_d"] / k, ref["fd_d"] / k, ref["fdd_d"] / k
        zero = 0 * ref["f_d"]
        x_d = ca.vertcat(self.wall_x + ref["f_d"] / k, ref["y_d"])
        xd_d, xdd_d = ca.vertcat(ref["fd_d"] / k, zero), ca.vertcat(ref["fdd_d"] / k, zero)
        return self.arm.task_reference({"x_d": x_d, "xd_d": xd_d, "xdd_d": xdd_d})

    def law(self, t, q, qd, xc, ref):
        if self.k_e is None:
            return self._force_coordinates_law(xc, ref)
        x_d, xd_d, xdd_d = self.task_reference(ref)
        if self.wall_x is None:
            lam, K_D, gamma = self._gains()
            x, xd = q[0], qd[0]
            x_e, xd_e = x - x_d, xd - xd_d
            s = xd_e + lam * x_e
            xrdd = xdd_d - lam * xd_e
            f = xc[0] * xrdd + self.k_e * x - K_D * s
            return ca.vertcat(f, 0 * f), -gamma * xrdd * s
        arm = self.arm
        F, theta_hat_dot, aux = arm.task_law(q, qd, xc, x_d, xd_d, xdd_d)
        push = ca.DM.zeros(F.shape[0], 1)
        push[0] = 1
        F = F + push * (self.k_e * ca.fmax(0, aux["x"][0] - self.wall_x))
        return ca.mtimes(aux["J"].T, F), theta_hat_dot

    def _force_coordinates_law(self, xc, ref):
        """m and k_e unknown: the law on the measured force z = f_e (module docstring)."""
        if "f_e" not in ref:
            raise ValueError("force control with unknown k_e needs a plant that measures the contact force")
        lam, K_D, gamma = self._gains()
        z_e, zd_e = ref["f_e"] - ref["f_d"], ref["fd_e"] - ref["fd_d"]
        s = zd_e + lam * z_e
        zrdd = ref["fdd_d"] - lam * zd_e
        f = xc[0] * zrdd + ref["f_e"] - K_D * s
        return ca.vertcat(f, 0 * f), -gamma * zrdd * s

    def _gains(self) -> tuple:
        """(lambda, K_D, gamma) of the 1-DOF laws (1 x 1 gains)."""
        return tuple(as_ca(g)[0, 0] for g in (self.lam, self.K_D, self.Gamma))

    def desired(self, t, xc, ref) -> dict:
        if self.k_e is None:
            nan = ca.DM([float("nan"), float("nan")]) + 0 * ref["f_d"]   # no position target
            return {"q_d": nan, "qd_d": nan, "qdd_d": nan, "f_d": ref["f_d"]}
        x_d, xd_d, xdd_d = self.task_reference(ref)
        if self.wall_x is None:
            zero = 0 * x_d
            return {"q_d": ca.vertcat(x_d, zero), "qd_d": ca.vertcat(xd_d, zero),
                    "qdd_d": ca.vertcat(xdd_d, zero), "f_d": ref["f_d"]}
        out = self.arm.desired_of_task(x_d, xd_d, xdd_d)
        return {**out, "f_d": ref["f_d"]}

    def logged(self, t, q, qd, xc, ref) -> dict:
        if self.wall_x is None:
            return {}
        return self.arm.logged_of_task(q, qd, xc, *self.task_reference(ref))


class ForceSpec(TaskLawSpec):
    """On mass_spring: K_D, lam, Gamma scalars, theta_hat0 = [m_hat(0)]; on arm_wall: n x n, n x n,
    p x p, p (p = len(theta); rr: 2x2, 2x2, 9x9, 9)."""

    type: Literal["force"]
    k_e: Number | None = Field(None, gt=0, description="environment stiffness the controller uses [N/m] "
                              "(known, Table I); leave out on mass_spring for m and k_e both unknown")
    wall_x: Number | None = Field(None, description="wall position the controller uses [m] (plant arm_wall)")
    K_D: Gain = Field(100.0, description="damping on s [N s/m]")
    lam: Gain = Field(10.0, description="lambda [1/s]")
    Gamma: Gain = Field(300.0, description="adaptation gain (1x1 for m_hat, len(theta) square on the arm)")

    def build(self, plant, robot=None):
        if not plant.robot:                 # the 1-DOF model of eq. 16 (a mass on a spring)
            return ForceControl(self.k_e, gain_matrix(self.K_D, 1, "K_D"), gain_matrix(self.lam, 1, "lam"),
                                gain_matrix(self.Gamma, 1, "Gamma"), theta0(self.theta_hat0, 1))
        return ForceControl(self.k_e, wall_x=self.wall_x, **self.task_law_fields(robot or default_robot()))


def check_force(spec, scenario, label: str) -> None:
    """wall_x and the reference's y_d on a robot plant (the arm on a wall) only; there, a planar
    robot and the task path check."""
    plant = scenario.plant_entry
    on_wall = plant.robot
    wall = "a robot plant with a wall (the arm pushing on it)"
    if on_wall and spec.wall_x is None:
        raise ValueError(f"{label}.wall_x: required on plant {plant.name} (the controller's wall position)")
    if not on_wall and spec.wall_x is not None:
        raise ValueError(f"{label}.wall_x: is for {wall} only, not plant {plant.name}")
    if on_wall != (scenario.reference.y_d is not None):
        raise ValueError("reference.y_d: " + (f"required on plant {plant.name} (the tip height along the wall)"
                                              if on_wall else f"is for {wall} only, not plant {plant.name}"))
    if on_wall:
        coordinates = task_coordinates(scenario, label)
        if "z" in coordinates:
            raise ValueError(f"{label}.type: {spec.type} (a wall in the x-y plane) is planar; robot "
                             f"{scenario.robot_model.name}'s task coordinates are {', '.join(coordinates)}")
        check_task_path(spec, scenario, label)


def certificate(c: ForceControl, plant) -> Certificate:
    return Certificate("adaptive_force_wall" if c.wall_x is not None else
                       "adaptive_force" if c.k_e is not None else "adaptive_force_unknown_stiffness")


def certified_law(c: ForceControl, t, q, qd, xc, sig):
    m = certified.m
    k = c.k_e
    lam, K_D, gamma = (float(m(v).ravel()[0]) for v in (c.lam, c.K_D, c.Gamma))
    if k is None:
        # certificate adaptive_force_unknown_stiffness, on z = f_e (a = m / k_e): s = zdot_e + lam z_e,
        #   f = a_hat zrdd + z - K_D s, a_hat_dot = -gamma zrdd s
        z_e, zd_e = sig["f_e"] - sig["f_d"], sig["fd_e"] - sig["fd_d"]
        s, zrdd = zd_e + lam * z_e, sig["fdd_d"] - lam * zd_e
        f = xc[0] * zrdd + sig["f_e"] - K_D * s
        return np.array([f.item(), 0.0]), np.array([-gamma * (zrdd * s).item()])
    x_d, xd_d, xdd_d = sig["f_d"] / k, sig["fd_d"] / k, sig["fdd_d"] / k     # f_e = k_e x (eq. 16)
    if c.wall_x is None:
        # certificate adaptive_force, eqs. 16-18: f = m_hat xrdd + k_e x - K_D s, m_hat_dot = -gamma xrdd s
        s = (qd[0] - xd_d) + lam * (q[0] - x_d)
        xrdd = xdd_d - lam * (qd[0] - xd_d)
        f = xc[0] * xrdd + k * q[0] - K_D * s
        return np.array([f.item(), 0.0]), np.array([-gamma * (xrdd * s).item()])
    # certificate adaptive_force_wall: x_d = (wall_x + f_d / k_e, y_d[, phi_d]); F + (k_e (x - wall_x)^+, 0..)
    tip = {"x_d": np.array([c.wall_x + x_d.item(), sig["y_d"].item()]),
           "xd_d": np.array([xd_d.item(), 0.0]), "xdd_d": np.array([xdd_d.item(), 0.0])}
    F, theta_hat_dot, J = certified.task_law(c, q, qd, xc, *certified.task_reference(c, tip))
    F[0] += k * max(0.0, certified.robot(c).task_x(q)[0] - c.wall_x)
    return J.T @ F, theta_hat_dot


ForceControl.certified_law = staticmethod(certified_law)

register_controller(ControllerEntry(
    "force", ForceControl, ForceSpec, space="task", consumes=("f_d", "fd_d", "fdd_d"), plant_spaces=("task",),
    needs_robot=False, check=check_force, certificate=certificate, certified_law=certified_law, exportable=False,
    export_note="with k_e unknown the law reads the measured contact force f_e, fd_e (the plant's sensor), which "
                "an exported step(t, q, qd) does not take",
    examples=lambda n, plant: ([{"k_e": 5000.0, "wall_x": 1.1, **({"phi_d": 0.2} if n == 3 else {})}]
                               if plant.robot else [{"k_e": 1000.0}, {}])))
