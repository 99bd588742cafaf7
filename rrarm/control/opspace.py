"""Operational-space adaptive motion control, paper V.B (eqs. 12-15), with the corrected signs of
docs/design.md §3 carried over to the task space, on any robot with square task coordinates x
(rrarm.control.task_space: the tip position for 2 joints, the tip position and the last link's angle
phi for 3; x(q), J(q), Jdot(q, qd) the belief's task functions; the notation of law blocks:
docs/design.md §3):

```law OperationalSpace
J = J(q)
x_d = stack(x_d, phi_d) if phi_d is not None else x_d       # planar3: (x, y, phi), phi held at phi_d
xd_d = stack(xd_d, 0) if phi_d is not None else xd_d
xdd_d = stack(xdd_d, 0) if phi_d is not None else xdd_d
x_e = x(q) - x_d
xd_e = J @ qd - xd_d
s = xd_e + lam @ x_e                        # s_x = xd - xrd
xrd = xd_d - lam @ x_e
xrdd = xdd_d - lam @ xd_e
w = abs(det(J)) / det_scale                 # singularity measure (rr, planar3: |sin q2|)
mu2 = mu_max^2 * (1 - (w / w0)^2) if w < w0 else 0
J_inv = J^T @ (J @ J^T + mu2 * I)^-1        # J^-1 outside the band w < w0, damped inside it
qrd = J_inv @ xrd
qrdd = J_inv @ (xrdd - Jdot(q, qd) @ qrd)
Y_x = J_inv^T @ Y(q, qd, qrd, qrdd)         # eq. 13
F = Y_x @ theta_hat - K_D @ s               # eqs. 6, 12
tau = J^T @ F
theta_hat_dot = -Gamma @ Y_x^T @ s if mu2 == 0 else 0 * theta_hat      # eq. 7; held inside the band
```

Outside the band J_inv = J^-1: qrd = J^-1 xrd, qrdd = J^-1 (xrdd - Jdot qrd), Y_x = J^-T Y(q, qd, qrd, qrdd),
so that Y_x theta = M_x xrdd + V_x xrd + G_x, M_x = J^-T H J^-1, V_x = J^-T (C - H J^-1 Jdot) J^-1,
G_x = J^-T G (eq. 13; for rr this is the generated rrarm_rr_Yx of derive/opspace.py, checked in the
tests), theta the robot's (rr: the 9 entries of eq. 22).  With the plant M_x xdd + V_x xd + G_x = F (eq. 13) the error dynamics are
M_x s_x_dot + (V_x + K_D) s_x = Y_x theta_tilde, theta_tilde = theta_hat - theta, and with

    V = 1/2 (s_x^T M_x s_x + theta_tilde^T Gamma^-1 theta_tilde)                         (eq. 14)
    Vdot = -s_x^T K_D s_x + 1/2 s_x^T (Mdot_x - 2 V_x) s_x = -s_x^T K_D s_x  <= 0

The paper's eq. 15, Vdot = -s^T (K_D + V_x) s, keeps a V_x term: it cancels exactly because
Mdot_x - 2 V_x is skew-symmetric (s^T V_x s on its own is not zero).  The argument needs M_x > 0,
i.e. det J != 0, along the motion; joint friction D is not in the model (theta has no d1, d2).

The lengths in x, J, Jdot and Y_x are kinematic and known (the controller's ``model``, a belief of the
scenario's robot); the dynamic parameters in theta are what theta_hat estimates, ``model``'s masses
are unused (a standard-theta Y also reads the known lengths and g).

Singularities (det J = 0; rr and planar3: det J = L1 L2 sin q2).  A scenario's desired path is checked before it runs
(rrarm.scenario rejects a path that leaves the workspace or comes near a singular circle), but a
transient can still bring q close to one.  So the law measures w = |det J| / scale (rr, planar3:
|sin q2|; rrarm.control.task_space) and, inside the band w < w0, replaces J^-1 by the damped
least-squares inverse

    J# = J^T (J J^T + mu^2 I)^-1,   mu^2 = mu_max^2 (1 - (w / w0)^2)       (variable damping,
                                                                            Nakamura & Hanafusa 1986)
    Y_x = J#^T Y(q, qd, J# xrd, J# (xrdd - Jdot J# xrd))                   (the block's J_inv = J#)

mu = 0 at w = w0, so the switch is continuous; at w = 0 everything stays bounded (never a NaN).
Inside the band the adaptation is held (theta_hat_dot = 0): Y_x grows like |J^-1|^2 ~ 1/w^2 (and
faster with the velocity terms), so the adaptation's own rate Gamma |Y_x|^2 grows like 1/w^4..1/w^6
and the estimates would be driven by an inertia the damped law does not model.  Inside the band
the Lyapunov argument above does not hold.  Every visit is logged: the signals ``det_J``
(of the model, signed) and ``mu2`` (the damping mu^2 in use, 0 outside the band),
which the metrics summarise (minimum |det J|, time spent damped, largest mu).

Measured (RK4, dt = 1e-3, Gamma = 300 I, K_D = 200 I, lambda = 10): starting in the band at
q2 = 0.05 a centimetre off the path, the arm leaves the band in 0.08 s and converges; starting at
q2 = 0.02 two centimetres off, the adaptation switched on at w = w0 = 0.2 with joint rates of a few
rad/s is too stiff for the fixed step and the run diverges (rrarm reports it).  So keep the desired
path away from singular configurations (the scenario check's min_distance: 0.05 m keeps
|sin q2| >= 0.3 for the paper's arm) and start near it.

``desired()`` also gives a joint-space q_d, qd_d, qdd_d, by inverse kinematics of x_d on the
elbow branch ``elbow`` (the sign of sin q2), in closed form where the task workspace is the two-link
annulus (rr, rr_standard, planar3): it is used only for logging and joint-space metrics.  On other
robots (rp) there is no closed form here and the joint-space desired values are logged as NaN (the
task-space metrics are complete).

On planar3 the third task coordinate is phi, the last link's absolute angle; its desired value is
the controller's ``phi_d`` (held constant).  On a 3-joint spatial robot the task is the tip position
(x, y, z); on a 6-joint one the tip pose: x = [p; e_o], e_o the orientation error relative to the
controller's ``orientation_d`` (held), and xrdd uses d e_o/dt = E omega (rrarm.control.pose, which
states the Lyapunov argument for that case).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar, Literal, Union

import casadi as ca
import numpy as np
from pydantic import Field, field_validator

from rrarm.model.spec_robot import belief, default_robot, robot_of
from rrarm.model.spec_types import Elbow, Gain, Number, Spec
from rrarm.model.workspace import check_task_path_of, sample_path
from rrarm.control import certified
from rrarm.control.base import ModelBelief, as_ca, check_shape, gain_matrix, robot_functions
from rrarm.control.registry import Certificate, ControllerEntry, register_controller
from rrarm.control.pose import pose_coordinates, rotation_matrix
from rrarm.control.specs import joint_gain, model_params, n_theta, sized, theta0
from rrarm.control.task_space import SingularityDamping, TaskFunctions, damped_inverse, task_of


@dataclass(frozen=True)
class OperationalSpace(ModelBelief):
    K_D: np.ndarray          # (m, m) task-space damping [N s/m] (m = n task coordinates)
    lam: np.ndarray          # (m, m) lambda [1/s]
    Gamma: np.ndarray        # (p, p) adaptation gain, p = len(theta)
    theta_hat0: np.ndarray   # (p,)
    model: object = None     # Robot or ArmParameters (rr): the kinematics used; None: rr nominal
    damping: SingularityDamping = field(default_factory=SingularityDamping)
    elbow: int = 1           # branch of the logged joint-space q_d: sign of sin q2
    phi_d: float | None = None   # desired last-link angle [rad] when the task has orientation
    orientation_d: tuple | None = None   # desired tip orientation (rotation vector [rad]) when the task is the pose
    name: ClassVar[str] = "opspace"
    parametric: ClassVar[bool] = True    # gains, theta_hat0, the belief's p, damping, phi_d may be symbols
    # R_d is the rotation matrix of orientation_d (NumPy, rrarm.model.rotations): the twin gets it as
    # numbers of its own (rrarm.sim.twin).
    derived_inputs: ClassVar[tuple] = ("R_d",)

    def __post_init__(self):
        robot = self.robot
        task = self.task                             # ValueError on a robot without a square task
        p = len(robot.theta_names)
        check_shape("theta_hat0", self.theta_hat0, (p,), robot)
        check_shape("Gamma", self.Gamma, (p, p), robot)
        self._check_joint_gains("K_D", "lam")
        if self.elbow not in (1, -1):
            raise ValueError(f"elbow must be +1 or -1 (the sign of sin q2), got {self.elbow}")
        if task.has_orientation != (self.phi_d is not None):
            raise ValueError(phi_d_problem(robot, task.info["coordinates"]))
        if task.has_pose != (self.orientation_d is not None):
            raise ValueError(orientation_d_problem(robot, task.has_pose))
        if self.orientation_d is not None:
            check_shape("orientation_d", np.asarray(self.orientation_d, float), (3,), robot)

    @property
    def task(self) -> TaskFunctions:
        return TaskFunctions(self.robot, robot_functions(self.robot))

    @property
    def n_states(self) -> int:
        return self.theta_hat0.shape[0]        # a column of symbols on the twin

    def initial_state(self):
        return np.asarray(self.theta_hat0, float)

    def state_names(self):
        return [f"theta_hat{i + 1}" for i in range(self.n_states)]

    # -- the law ----------------------------------------------------------------------------
    def task_reference(self, ref) -> tuple:
        """(x_d, xd_d, xdd_d) from the reference signals (the tip path, and phi_d held)."""
        x_d, xd_d, xdd_d = ref["x_d"], ref["xd_d"], ref["xdd_d"]
        zero = 0 * x_d[0]
        if self.orientation_d is not None:           # the pose: [p_d; e_o = 0], [v_d; omega_d = 0], [a_d; 0]
            z3 = ca.vertcat(zero, zero, zero)
            return ca.vertcat(x_d, z3), ca.vertcat(xd_d, z3), ca.vertcat(xdd_d, z3)
        if self.phi_d is None:
            return x_d, xd_d, xdd_d
        return ca.vertcat(x_d, self.phi_d + zero), ca.vertcat(xd_d, zero), ca.vertcat(xdd_d, zero)

    def task_law(self, q, qd, theta_hat, x_d, xd_d, xdd_d) -> tuple:
        """(F, theta_hat_dot, aux): the task-space force of eq. 12's F and the adaptive law; aux
        holds J, x, xd, s (s_x), det_J, mu2, Yx."""
        task, robot = self.task, self.robot
        p = as_ca(robot.p)
        lam = as_ca(self.lam)
        x, J, Jdot = task.x(q, p), task.J(q, p), task.Jdot(q, qd, p)
        xd = ca.mtimes(J, qd)
        xd_e = xd - xd_d
        e_dot = xd_e
        if self.orientation_d is not None:
            # the pose (rrarm.control.pose): x = [p; e_o], d e_o/dt = E omega, so that xrdd is the exact
            # derivative of xrd along the motion
            x, E = pose_coordinates(robot_functions(robot), q, p, self.R_d)
            e_dot = ca.vertcat(xd_e[:3], ca.mtimes(E, xd_e[3:]))
        x_e = x - x_d
        s = xd_e + ca.mtimes(lam, x_e)
        xrd = xd_d - ca.mtimes(lam, x_e)
        xrdd = xdd_d - ca.mtimes(lam, e_dot)
        det_J = ca.det(J)
        mu2 = self.damping.mu2(task.measure(det_J, p))
        # J# = J^-1 outside the band (mu2 = 0), the damped inverse inside it.
        Jp = damped_inverse(J, mu2)
        qrd = ca.mtimes(Jp, xrd)
        qrdd = ca.mtimes(Jp, xrdd - ca.mtimes(Jdot, qrd))
        Yx = ca.mtimes(Jp.T, robot_functions(robot).Y(q, qd, qrd, qrdd, p))
        F = ca.mtimes(Yx, theta_hat) - ca.mtimes(as_ca(self.K_D), s)
        # Adaptation is held inside the band: there Y_x ~ |J#|^2 is large and the estimates would
        # be driven by an inertia the law does not model (see the module docstring).
        theta_hat_dot = ca.if_else(mu2 > 0, ca.DM.zeros(self.n_states), -ca.mtimes(as_ca(self.Gamma), ca.mtimes(Yx.T, s)))
        return F, theta_hat_dot, {"J": J, "x": x, "xd": xd, "s": s, "det_J": det_J, "mu2": mu2, "Yx": Yx,
                                    "qrd": qrd, "qrdd": qrdd}

    @cached_property
    def R_d(self) -> np.ndarray | None:
        """The desired tip orientation as a rotation matrix (the pose task; None otherwise)."""
        return None if self.orientation_d is None else rotation_matrix(self.orientation_d)

    def law(self, t, q, qd, xc, ref):
        F, theta_hat_dot, aux = self.task_law(q, qd, xc, *self.task_reference(ref))
        return ca.mtimes(aux["J"].T, F), theta_hat_dot

    # -- logging ----------------------------------------------------------------------------
    def desired(self, t, xc, ref) -> dict:
        return self.desired_of_task(*self.task_reference(ref))

    def desired_of_task(self, x_d, xd_d, xdd_d) -> dict:
        """The task reference and its joint-space image (module docstring)."""
        out = {"x_d": x_d, "xd_d": xd_d, "xdd_d": xdd_d}
        task, p = self.task, as_ca(self.robot.p)
        q_d = task.inverse_kinematics(x_d, p, self.elbow)
        if q_d is None:                      # no closed form for this robot: not logged (docstring)
            nan = ca.DM.nan(self.n, 1) + 0 * x_d[0]
            return {"q_d": nan, "qd_d": nan, "qdd_d": nan, **out}
        J = task.J(q_d, p)
        Jp = damped_inverse(J, self.damping.mu2(task.measure(ca.det(J), p)))
        qd_d = ca.mtimes(Jp, xd_d)
        qdd_d = ca.mtimes(Jp, xdd_d - ca.mtimes(task.Jdot(q_d, qd_d, p), qd_d))
        return {"q_d": q_d, "qd_d": qd_d, "qdd_d": qdd_d, **out}

    def logged(self, t, q, qd, xc, ref) -> dict:
        return self.logged_of_task(q, qd, xc, *self.task_reference(ref))

    def logged_of_task(self, q, qd, xc, x_d, xd_d, xdd_d) -> dict:
        """Task-space signals of the run: x, xd (through the model's kinematics), det_J, mu2."""
        _, _, aux = self.task_law(q, qd, xc, x_d, xd_d, xdd_d)
        return {"x": aux["x"], "xd": aux["xd"], "det_J": aux["det_J"], "mu2": aux["mu2"]}


# -- the scenario side ------------------------------------------------------------------------------------
class SingularitySpec(Spec):
    w0: Number = Field(0.2, gt=0, le=1, description="damped least squares (and adaptation held) inside "
                                                   "w < w0, w = |det J| / scale (rr, planar3: |sin q2|)")
    mu_max: Number = Field(0.03, gt=0, description="damping mu at the singularity")
    min_distance: Number = Field(0.05, ge=0, description="a desired path closer than this [m] to a singular "
                                                        "configuration is rejected (rrarm.model.workspace)")

    def build(self):
        return SingularityDamping(self.w0, self.mu_max)


class TaskLawSpec(Spec):
    """What the operational-space law shares (opspace, and force on a wall)."""

    model: dict[str, Number] = Field(default_factory=dict, description="controller's kinematics (lengths); "
                                     "default the robot's nominal")
    elbow: Elbow = Field(1, description="elbow branch (sign of sin q2) of the logged joint-space q_d")
    phi_d: Number | None = Field(None, description="desired angle of the last link [rad], held; required where "
                                 "the task coordinates include it (planar3: x, y, phi)")
    singularity: SingularitySpec = Field(default_factory=SingularitySpec)
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"

    _model = field_validator("model")(classmethod(model_params))

    def task_law_fields(self, robot) -> dict:
        """The OperationalSpace fields of the spec on the robot (m task coordinates, p = len(theta))."""
        m, p = robot.n, n_theta(robot, False)
        return dict(K_D=gain_matrix(self.K_D, m, "K_D"), lam=gain_matrix(self.lam, m, "lam"),
                    Gamma=gain_matrix(self.Gamma, p, "Gamma"), theta_hat0=theta0(self.theta_hat0, p),
                    model=belief(robot, self.model), damping=self.singularity.build(), elbow=self.elbow,
                    phi_d=self.phi_d)


class OpSpaceSpec(TaskLawSpec):
    type: Literal["opspace"]
    orientation_d: tuple[Number, Number, Number] | None = Field(
        None, description="desired tip orientation, a rotation vector in the base frame [rad], held; required "
        "where the task is the tip pose (6-joint spatial robots: rrarm.control.pose)")
    K_D: Gain = Field(200.0, description="task-space damping [N s/m], m x m (m = the robot's n)")
    lam: Gain = Field(10.0, description="lambda [1/s], m x m")
    Gamma: Gain = Field(300.0, description="adaptation gain, len(theta) square (rr: 9x9); scalar = x I")

    _joint_gains = field_validator("K_D", "lam")(classmethod(joint_gain))

    @field_validator("Gamma")
    @classmethod
    def _gamma(cls, v, info):
        robot = robot_of(info)
        return sized(v, n_theta(robot, False), info, robot)

    def build(self, plant, robot=None):
        return OperationalSpace(**self.task_law_fields(robot or default_robot()), orientation_d=self.orientation_d)


def task_coordinates(scenario, label: str) -> list:
    """The names of the scenario robot's task coordinates; ValueError (naming `label`) without them."""
    try:
        return task_of(scenario.robot_model)["coordinates"]
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None


def check_task_path(spec, scenario, label: str) -> None:
    """The controller against the robot (square task coordinates, phi_d), the elbow branch against
    plant.q0, and the desired task path against the workspace and its singular configurations,
    sampled densely over [0, t_final] (rrarm.model.workspace)."""
    robot = scenario.robot_model
    coordinates = task_coordinates(scenario, label)
    if ("phi" in coordinates) != (spec.phi_d is not None):
        raise ValueError(f"{label}.{phi_d_problem(robot, coordinates)}")
    pose = "orientation" in task_of(robot)
    if pose != (getattr(spec, "orientation_d", None) is not None):
        raise ValueError(f"{label}.{orientation_d_problem(robot, pose)}")
    position = [c for c in coordinates if c in ("x", "y", "z")]
    center = getattr(scenario.reference, "center", None)
    if center is not None and len(center) != len(position):
        raise ValueError(f"reference.center: robot {robot.name}'s tip position is ({', '.join(position)}): "
                         f"{len(position)} entries, got {len(center)}")
    try:
        controller = spec.build(scenario.plant_entry, robot)
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    plant = scenario.build_plant()
    law = getattr(controller, "arm", controller)          # force control on a wall: its opspace law
    task = law.task
    if task.info.get("workspace") and math.sin(plant.q0[1]) * law.elbow < 0:
        raise ValueError(f"{label}.elbow: {law.elbow}, but plant.q0 has sin q2 = {math.sin(plant.q0[1]):.3g} "
                         "(the other elbow branch)")
    reference, sim = scenario.reference.build(), scenario.simulation
    spacing = min(sim.output_dt, sim.t_final / 20000)
    for _, seconds, _ in getattr(reference, "time_scales", list)():    # 2000 samples per period at least
        spacing = min(spacing, seconds / 2000)
    t, x = sample_path(lambda ts: controller.task_reference(reference.signals(ts))[0], sim.t_final, spacing)
    problem = check_task_path_of(plant.robot, task.info, t, x, plant.q0, spec.singularity.min_distance,
                                 law.damping.w0, R_d=law.R_d if law.orientation_d is not None else None)
    if problem:
        raise ValueError(f"reference: {problem}")


def phi_d_problem(robot, coordinates) -> str:
    """One line: phi_d given where the task has no planar angle, or missing where it has one."""
    if "phi" in coordinates:
        return f"phi_d: required on robot {robot.name} (task coordinates {', '.join(coordinates)})"
    return f"phi_d: robot {robot.name}'s task coordinates are {', '.join(coordinates)} (no planar angle phi)"


def orientation_d_problem(robot, pose: bool) -> str:
    """One line: orientation_d missing where the task is the tip pose, or given where it is not."""
    if pose:
        return f"orientation_d: required on robot {robot.name} (the task is the tip pose: position and orientation)"
    return f"orientation_d: robot {robot.name}'s task has no spatial orientation"


def certified_law(c: OperationalSpace, t, q, qd, xc, sig):
    # certificate adaptive_operational_space: tau = J^T F (rrarm.control.certified.task_law), or the
    # pose law on a 6-joint spatial robot (rrarm.control.certified.pose_law)
    if c.orientation_d is not None:
        return certified.pose_law(c, q, qd, xc, *(certified.m(sig[k]) for k in ("x_d", "xd_d", "xdd_d")))
    F, theta_hat_dot, J = certified.task_law(c, q, qd, xc, *certified.task_reference(c, sig))
    return J.T @ F, theta_hat_dot


OperationalSpace.certified_law = staticmethod(certified_law)

register_controller(ControllerEntry("opspace", OperationalSpace, OpSpaceSpec, space="task",
                                    consumes=("x_d", "xd_d", "xdd_d"), plant_spaces=("joint", "task"),
                                    needs_robot=True, check=check_task_path,
                                    certificate=Certificate("adaptive_operational_space"),
                                    certified_law=certified_law, exportable=True,
                                    examples=lambda n, plant: [{"phi_d": 0.5} if n == 3 else {}]))
