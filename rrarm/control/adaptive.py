"""Joint-space adaptive control, Slotine-Li form of paper eqs. 6-7 (corrected signs; the notation of
law blocks: docs/design.md §3):

```law SlotineLi
e = q - q_d
edot = qd - qd_d
s = edot + lam @ e                       # the paper prints a minus
qrd = qd_d - lam @ e
qrdd = qdd_d - lam @ edot                # so s = qd - qrd
Y = Y_friction(q, qd, qrd, qrdd) if friction else Y(q, qd, qrd, qrdd)
tau = Y @ theta_hat - K_D @ s            # eq. 6
theta_hat_dot = -Gamma @ Y^T @ s         # eq. 7
```

On any robot (`model`, the controller's belief: a rrarm.Robot, or ArmParameters for rr): theta_hat
has len(robot.theta_names) entries (rr: the 9 of eq. 22), or len(robot.theta_friction_names) with
the friction d1..dn (and the Coulomb and offset terms of a robot that declares them, F_c tanh(qd / eps)
at the measured qd and tau_0: docs/robots.md, "Joint terms").
Y takes the belief's p: eq. 22's Y does not depend on it (any valid p gives the same Y), a
standard-theta Y does through the known lengths L_i and g (docs/robots.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from typing import Literal, Union

from pydantic import Field, field_validator

from rrarm.model.spec_robot import belief, default_robot, robot_of
from rrarm.model.spec_types import Flag, Gain, Number, Spec
from rrarm.control.base import ModelBelief, as_ca, gain_matrix, robot_functions, trajectory_desired
from rrarm.control import certified
from rrarm.control.registry import Certificate, ControllerEntry, register_controller
from rrarm.control.specs import joint_gain, model_params, n_theta, sized, theta0


@dataclass(frozen=True)
class SlotineLi(ModelBelief):
    K_D: np.ndarray          # (n, n)
    lam: np.ndarray          # (n, n) lambda, usually lambda I
    Gamma: np.ndarray        # (p, p) adaptation gain
    theta_hat0: np.ndarray   # (p,)
    friction: bool = False
    model: object = None     # Robot or ArmParameters (rr); None: rr with the paper's defaults
    name: ClassVar[str] = "adaptive"
    parametric: ClassVar[bool] = True     # gains, theta_hat0 and the belief's p may be symbols

    def __post_init__(self):
        robot = self.robot
        p = self.n_theta
        if np.shape(self.theta_hat0) != (p,):
            raise ValueError(f"theta_hat0 must have {p} entries for robot {robot.name}, got {np.shape(self.theta_hat0)}")
        if np.shape(self.Gamma) != (p, p):
            raise ValueError(f"Gamma must be {p}x{p} for robot {robot.name}, got {np.shape(self.Gamma)}")
        self._check_joint_gains("K_D", "lam")

    @property
    def n_theta(self) -> int:
        """len(theta), or len(theta_friction) with the friction parameters."""
        return n_theta(self.robot, self.friction)

    @property
    def n_states(self) -> int:
        return self.n_theta          # == len(theta_hat0) (checked); also on the symbolic twin

    def initial_state(self):
        return np.asarray(self.theta_hat0, float)

    def state_names(self):
        return [f"theta_hat{i + 1}" for i in range(self.n_states)]

    def sliding(self, q, qd, ref):
        """(s, qrd, qrdd) of the corrected eq. 8."""
        lam = as_ca(self.lam)
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        qrd = ref["qd_d"] - ca.mtimes(lam, e)
        qrdd = ref["qdd_d"] - ca.mtimes(lam, edot)
        return qd - qrd, qrd, qrdd

    def law(self, t, q, qd, xc, ref):
        s, qrd, qrdd = self.sliding(q, qd, ref)
        fn, robot = robot_functions(self.robot), self.robot
        Y = (fn.Y_friction if self.friction else fn.Y)(q, qd, qrd, qrdd, as_ca(robot.p))
        tau = ca.mtimes(Y, xc) - ca.mtimes(as_ca(self.K_D), s)
        theta_hat_dot = -ca.mtimes(as_ca(self.Gamma), ca.mtimes(Y.T, s))
        return tau, theta_hat_dot

    desired = staticmethod(trajectory_desired)


class AdaptiveLawSpec(Spec):
    friction: Flag = Field(False, description="estimate d1..dn too, and the declared Coulomb and offset terms "
                           "(theta_friction; rr: 11)")
    K_D: Gain = 100.0
    lam: Gain = 5.0
    Gamma: Gain = Field(10.0, description="adaptation gain, len(theta) square (rr: 9x9, 11x11 with friction); "
                        "scalar = x I")
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"
    model: dict[str, Number] = Field(default_factory=dict, description="the known geometry L_i, g a standard-theta "
                                     "regressor uses; default the robot's nominal")

    _joint_gains = field_validator("K_D", "lam")(classmethod(joint_gain))
    _model = field_validator("model")(classmethod(model_params))

    @field_validator("Gamma")
    @classmethod
    def _gamma(cls, v, info):
        robot = robot_of(info)
        return sized(v, n_theta(robot, info.data.get("friction", False)), info, robot)

    @field_validator("theta_hat0")
    @classmethod
    def _theta0(cls, v, info):
        robot = robot_of(info)
        n = n_theta(robot, info.data.get("friction", False))
        if v != "zeros" and len(v) != n:
            raise ValueError(f"must have {n} entries for robot {robot.name}, got {len(v)}")
        return v

    def build(self, robot=None) -> SlotineLi:
        robot = robot or default_robot()
        n, p = robot.n, n_theta(robot, self.friction)
        return SlotineLi(K_D=gain_matrix(self.K_D, n, "K_D"), lam=gain_matrix(self.lam, n, "lam"),
                         Gamma=gain_matrix(self.Gamma, p, "Gamma"), theta_hat0=theta0(self.theta_hat0, p),
                         friction=self.friction, model=belief(robot, self.model))


class AdaptiveSpec(AdaptiveLawSpec):
    type: Literal["adaptive"]

    def build(self, plant, robot=None):
        return AdaptiveLawSpec.build(self, robot)


EVENT_NOTE = ("theta changes at the payload events: the certificate applies on each interval between them "
              "(theta piecewise constant)")


def certificate(c: SlotineLi, plant) -> Certificate:
    return Certificate("adaptive_joint_space" if c.friction else "adaptive_joint_space_no_friction",
                       event_notes=(EVENT_NOTE,))


def certified_law(c: SlotineLi, t, q, qd, xc, sig):
    # eqs. 6-7 corrected, certificates adaptive_joint_space (theta of eq. 22 + d1..dn, Y theta =
    # H qrdd + C qrd + G + D qrd) and adaptive_joint_space_no_friction (Y theta = H qrdd + C qrd + G):
    #   tau = Y(q, qd, qrd, qrdd) theta_hat - K_D s,   theta_hat_dot = -Gamma Y^T s
    s, qrd, qrdd = certified.sliding(certified.m(c.lam), q, qd, sig)
    r = certified.robot(c)
    Y = (r.Y_friction if c.friction else r.Y)(q, qd, qrd, qrdd)
    return Y @ xc - certified.m(c.K_D) @ s, certified.adaptation(certified.m(c.Gamma), Y, s)


SlotineLi.certified_law = staticmethod(certified_law)

register_controller(ControllerEntry("adaptive", SlotineLi, AdaptiveSpec, space="joint",
                                    consumes=("q_d", "qd_d", "qdd_d"), plant_spaces=("joint",), needs_robot=True,
                                    certificate=certificate, certified_law=certified_law, exportable=True,
                                    examples=lambda n, plant: [{}, {"friction": True}]))
