"""Operational-space adaptive motion control, paper V.B (eqs. 12-15), with the corrected signs of
docs/design.md §3 carried over to the task space:

    x = fk(q),  xd = J qd,  x_e = x - x_d,  xd_e = xd - xd_d
    s_x = xd_e + lambda x_e,  xrd = xd_d - lambda x_e,  xrdd = xdd_d - lambda xd_e   (so s_x = xd - xrd)
    F = Y_x(q, qd, xrd, xrdd) theta_hat - K_D s_x,   tau = J^T F                       (eqs. 6, 12)
    theta_hat_dot = -Gamma Y_x^T s_x                                                    (eq. 7)

Y_x theta = M_x xrdd + V_x xrd + G_x (generated rrarm_rr_Yx, derive/opspace.py), theta the 9 entries
of eq. 22.  With the plant M_x xdd + V_x xd + G_x = F (eq. 13) the error dynamics are
M_x s_x_dot + (V_x + K_D) s_x = Y_x theta_tilde, theta_tilde = theta_hat - theta, and with

    V = 1/2 (s_x^T M_x s_x + theta_tilde^T Gamma^-1 theta_tilde)                         (eq. 14)
    Vdot = -s_x^T K_D s_x + 1/2 s_x^T (Mdot_x - 2 V_x) s_x = -s_x^T K_D s_x  <= 0

The paper's eq. 15, Vdot = -s^T (K_D + V_x) s, keeps a V_x term: it cancels exactly because
Mdot_x - 2 V_x is skew-symmetric (s^T V_x s on its own is not zero).  The argument needs M_x > 0,
i.e. det J != 0, along the motion; joint friction D is not in the model (theta has no d1, d2).

The lengths L1, L2 in fk, J, Jdot and Y_x are kinematic and known (the controller's ``model``);
the dynamic parameters in theta are what theta_hat estimates, ``model``'s masses are unused.

Singularities (det J = L1 L2 sin q2 = 0).  A scenario's desired path is checked before it runs
(rrarm.scenario rejects a path that leaves the workspace or comes near a singular circle), but a
transient can still bring q close to one.  So the law measures w = |det J| / (L1 L2) = |sin q2|
and, inside the band w < w0, replaces J^-1 by the damped least-squares inverse

    J# = J^T (J J^T + mu^2 I)^-1,   mu^2 = mu_max^2 (1 - (w / w0)^2)       (variable damping,
                                                                            Nakamura & Hanafusa 1986)
    Y_x = J#^T Y(q, qd, J# xrd, J# (xrdd - Jdot J# xrd))                   (the generated Y_x with J^-1 -> J#)

mu = 0 at w = w0, so the switch is continuous; at w = 0 everything stays bounded (never a NaN).
Inside the band the adaptation is held (theta_hat_dot = 0): Y_x grows like |J^-1|^2 ~ 1/w^2 (and
faster with the velocity terms), so the adaptation's own rate Gamma |Y_x|^2 grows like 1/w^4..1/w^6
and the estimates would be driven by an inertia the damped law does not model.  Inside the band
the Lyapunov argument above does not hold.  Every visit is logged: the signals ``det_J``
(L1 L2 sin q2 of the model, signed) and ``mu2`` (the damping mu^2 in use, 0 outside the band),
which the metrics summarise (minimum |det J|, time spent damped, largest mu).

Measured (RK4, dt = 1e-3, Gamma = 300 I, K_D = 200 I, lambda = 10): starting in the band at
q2 = 0.05 a centimetre off the path, the arm leaves the band in 0.08 s and converges; starting at
q2 = 0.02 two centimetres off, the adaptation switched on at w = w0 = 0.2 with joint rates of a few
rad/s is too stiff for the fixed step and the run diverges (rrarm reports it).  So keep the desired
path away from singular configurations (the scenario check's min_distance: 0.05 m keeps
|sin q2| >= 0.3 for the paper's arm) and start near it.

``desired()`` also gives a joint-space q_d, qd_d, qdd_d, by inverse kinematics of x_d on the
elbow branch ``elbow`` (the sign of sin q2): it is used only for logging and joint-space metrics.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np

import math
from typing import Literal, Union

from pydantic import Field, field_validator

from rrarm.model.arm import ArmParameters
from rrarm.model.spec_robot import rr_params
from rrarm.model.spec_types import Elbow, Gain, Number, Spec
from rrarm.model.symbolic import functions
from rrarm.model.workspace import check_path, sample_path
from rrarm.control.base import gain_matrix
from rrarm.control.registry import Certificate, ControllerEntry, register_controller
from rrarm.control.specs import sized, theta0


@dataclass(frozen=True)
class SingularityDamping:
    """Damped least squares inside the band |det J| < w0 L1 L2 (see the module docstring)."""

    w0: float = 0.2        # band |sin q2| < 0.2: q2 within 11.5 deg of 0 or pi
    mu_max: float = 0.03   # [m] damping at the singularity (the smallest singular value of J is ~0.03 m
                           # at |sin q2| = 0.1 for the paper's arm)

    def __post_init__(self):
        if not (0 < self.w0 <= 1):
            raise ValueError(f"w0 must be in (0, 1], got {self.w0}")
        if not self.mu_max > 0:
            raise ValueError(f"mu_max must be positive, got {self.mu_max}")
        if not math.isfinite(self.mu_max * self.mu_max):      # the law uses mu_max^2
            raise ValueError(f"singularity.mu_max: {self.mu_max:g} is too large (mu_max^2 overflows a float64)")

    def mu2(self, w):
        return ca.if_else(w < self.w0, self.mu_max**2 * (1 - (w / self.w0) ** 2), 0)


def det2(A):
    return A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]


def damped_inverse(J, mu2):
    """J^T (J J^T + mu2 I)^-1 for a 2x2 J (equal to J^-1 when mu2 = 0 and J is regular)."""
    A = ca.mtimes(J, J.T) + mu2 * ca.DM.eye(2)
    adj = ca.vertcat(ca.horzcat(A[1, 1], -A[0, 1]), ca.horzcat(-A[1, 0], A[0, 0]))
    return ca.mtimes(J.T, adj) / det2(A)


def inverse_kinematics(x_d, xd_d, xdd_d, params: ArmParameters, elbow: int, damping: SingularityDamping):
    """(q_d, qd_d, qdd_d) of a task-space reference on one elbow branch (sign of sin q2); the
    joint rates through the damped inverse, so they stay finite at a singular point."""
    L1, L2 = params.L1, params.L2
    p = ca.DM(params.vector())
    c2 = (ca.sumsqr(x_d) - L1**2 - L2**2) / (2 * L1 * L2)
    c2 = ca.fmin(ca.fmax(c2, -1), 1)
    s2 = elbow * ca.sqrt(1 - c2**2)
    q2 = ca.atan2(s2, c2)
    q1 = ca.atan2(x_d[1], x_d[0]) - ca.atan2(L2 * s2, L1 + L2 * c2)
    q_d = ca.vertcat(q1, q2)
    J = functions().J(q_d, p)
    Jp = damped_inverse(J, damping.mu2(ca.fabs(det2(J)) / (L1 * L2)))
    qd_d = ca.mtimes(Jp, xd_d)
    qdd_d = ca.mtimes(Jp, xdd_d - ca.mtimes(functions().Jdot(q_d, qd_d, p), qd_d))
    return q_d, qd_d, qdd_d


@dataclass(frozen=True)
class OperationalSpace:
    K_D: np.ndarray          # (2, 2) task-space damping [N s/m]
    lam: np.ndarray          # (2, 2) lambda [1/s]
    Gamma: np.ndarray        # (9, 9) adaptation gain
    theta_hat0: np.ndarray   # (9,)
    model: ArmParameters = field(default_factory=ArmParameters)   # kinematics L1, L2 used
    damping: SingularityDamping = field(default_factory=SingularityDamping)
    elbow: int = 1           # branch of the logged joint-space q_d: sign of sin q2
    name: ClassVar[str] = "opspace"

    def __post_init__(self):
        if np.shape(self.theta_hat0) != (9,):
            raise ValueError(f"theta_hat0 must have 9 entries, got {np.shape(self.theta_hat0)}")
        if np.shape(self.Gamma) != (9, 9):
            raise ValueError(f"Gamma must be 9x9, got {np.shape(self.Gamma)}")
        if self.elbow not in (1, -1):
            raise ValueError(f"elbow must be +1 or -1 (the sign of sin q2), got {self.elbow}")

    @property
    def n_states(self) -> int:
        return 9

    def initial_state(self):
        return np.asarray(self.theta_hat0, float)

    def state_names(self):
        return [f"theta_hat{i + 1}" for i in range(9)]

    # -- the law ----------------------------------------------------------------------------
    def task_reference(self, ref) -> tuple:
        """(x_d, xd_d, xdd_d) from the reference signals."""
        return ref["x_d"], ref["xd_d"], ref["xdd_d"]

    def task_law(self, q, qd, theta_hat, x_d, xd_d, xdd_d) -> tuple:
        """(F, theta_hat_dot, aux): the task-space force of eq. 12's F and the adaptive law; aux
        holds J, x, xd, s (s_x), det_J, mu2."""
        fn = functions()
        L1, L2 = self.model.L1, self.model.L2
        p = ca.DM(self.model.vector())
        lam = ca.DM(self.lam)
        x, J, Jdot = fn.fk(q, p), fn.J(q, p), fn.Jdot(q, qd, p)
        xd = ca.mtimes(J, qd)
        x_e, xd_e = x - x_d, xd - xd_d
        s = xd_e + ca.mtimes(lam, x_e)
        xrd = xd_d - ca.mtimes(lam, x_e)
        xrdd = xdd_d - ca.mtimes(lam, xd_e)
        det_J = det2(J)
        mu2 = self.damping.mu2(ca.fabs(det_J) / (L1 * L2))
        # Regular: the generated Y_x.  In the band: J^-1 -> J# (both evaluated; if_else keeps one,
        # and discards the other even when it is Inf/NaN at an exact singularity).
        Jp = damped_inverse(J, mu2)
        qrd = ca.mtimes(Jp, xrd)
        qrdd = ca.mtimes(Jp, xrdd - ca.mtimes(Jdot, qrd))
        Y_damped = ca.mtimes(Jp.T, fn.Y(q, qd, qrd, qrdd, p))
        Yx = ca.if_else(mu2 > 0, Y_damped, fn.Yx(q, qd, xrd, xrdd, p))
        F = ca.mtimes(Yx, theta_hat) - ca.mtimes(ca.DM(self.K_D), s)
        # Adaptation is held inside the band: there Y_x ~ |J#|^2 is large and the estimates would
        # be driven by an inertia the law does not model (see the module docstring).
        theta_hat_dot = ca.if_else(mu2 > 0, ca.DM.zeros(self.n_states), -ca.mtimes(ca.DM(self.Gamma), ca.mtimes(Yx.T, s)))
        return F, theta_hat_dot, {"J": J, "x": x, "xd": xd, "s": s, "det_J": det_J, "mu2": mu2, "Yx": Yx}

    def law(self, t, q, qd, xc, ref):
        F, theta_hat_dot, aux = self.task_law(q, qd, xc, *self.task_reference(ref))
        return ca.mtimes(aux["J"].T, F), theta_hat_dot

    # -- logging ----------------------------------------------------------------------------
    def desired(self, t, xc, ref) -> dict:
        x_d, xd_d, xdd_d = self.task_reference(ref)
        q_d, qd_d, qdd_d = inverse_kinematics(x_d, xd_d, xdd_d, self.model, self.elbow, self.damping)
        return {"q_d": q_d, "qd_d": qd_d, "qdd_d": qdd_d, "x_d": x_d, "xd_d": xd_d, "xdd_d": xdd_d}

    def logged(self, t, q, qd, xc, ref) -> dict:
        """Task-space signals of the run: x, xd (through the model's kinematics), det_J, mu2."""
        _, _, aux = self.task_law(q, qd, xc, *self.task_reference(ref))
        return {"x": aux["x"], "xd": aux["xd"], "det_J": aux["det_J"], "mu2": aux["mu2"]}


# -- the scenario side (robot rr only: the 2-D tip position as task coordinates) -----------------------
def _gain(value, n: int, info):
    """Field validator body: the gain must give an n x n matrix (scalar, length-n list, n x n)."""
    return sized(value, n, info, None)


class SingularitySpec(Spec):
    w0: Number = Field(0.2, gt=0, le=1, description="damped least squares (and adaptation held) inside "
                                                   "|det J| < w0 L1 L2")
    mu_max: Number = Field(0.03, gt=0, description="damping mu at the singularity [m]")
    min_distance: Number = Field(0.05, ge=0, description="a desired path closer than this [m] to a singular "
                                                        "configuration is rejected (rrarm.model.workspace)")

    def build(self):
        return SingularityDamping(self.w0, self.mu_max)


class TaskLawSpec(Spec):
    """What the operational-space law on the arm shares (opspace, and force on rr_arm_wall)."""

    model: dict[str, Number] = Field(default_factory=dict, description="controller's kinematics L1, L2; default nominal")
    elbow: Elbow = Field(1, description="elbow branch (sign of sin q2) of the logged joint-space q_d")
    singularity: SingularitySpec = Field(default_factory=SingularitySpec)
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"

    _v = field_validator("model")(classmethod(lambda cls, v: (rr_params(v), v)[1]))


class OpSpaceSpec(TaskLawSpec):
    type: Literal["opspace"]
    K_D: Gain = Field(200.0, description="task-space damping [N s/m], 2x2")
    lam: Gain = Field(10.0, description="lambda [1/s], 2x2")
    Gamma: Gain = Field(300.0, description="adaptation gain, 9x9; scalar = x I")

    _joint_gains = field_validator("K_D", "lam")(classmethod(lambda cls, v, info: _gain(v, 2, info)))
    _gamma = field_validator("Gamma")(classmethod(lambda cls, v, info: _gain(v, 9, info)))

    def build(self, plant_kind, robot=None):
        return OperationalSpace(gain_matrix(self.K_D, 2, "K_D"), gain_matrix(self.lam, 2, "lam"),
                                gain_matrix(self.Gamma, 9, "Gamma"), theta0(self.theta_hat0, 9),
                                rr_params(self.model), self.singularity.build(), self.elbow)


def check_task_path(spec, scenario, label: str) -> None:
    """The elbow branch against plant.q0, and the desired end-effector path against the workspace
    and its singular configurations, sampled densely over [0, t_final] (rrarm.model.workspace)."""
    try:
        controller = spec.build(scenario.plant.kind, scenario.robot_model)
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    s2 = math.sin(scenario.build_plant().q0[1])
    if s2 * controller.elbow < 0:
        raise ValueError(f"{label}.elbow: {controller.elbow}, but plant.q0 has sin q2 = {s2:.3g} "
                         "(the other elbow branch)")
    params, reference, sim = rr_params(scenario.plant.params), scenario.reference.build(), scenario.simulation
    spacing = min(sim.output_dt, sim.t_final / 20000)
    if scenario.reference.type == "circle":
        spacing = min(spacing, abs(reference.period) / 2000)
    t, x = sample_path(lambda ts: controller.task_reference(reference.signals(ts))[0], sim.t_final, spacing)
    problem = check_path(t, x, params.L1, params.L2, spec.singularity.min_distance)
    if problem:
        raise ValueError(f"reference: {problem}")


register_controller(ControllerEntry("opspace", OperationalSpace, OpSpaceSpec, plants=("arm", "rr_arm_wall"),
                                    references=("circle",), task=True, check=check_task_path,
                                    certificate=lambda c, plant: Certificate("adaptive_operational_space"),
                                    examples=lambda n, plant: [{}]))
