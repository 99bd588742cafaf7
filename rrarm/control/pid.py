"""PID with filtered derivative, paper eq. 27 (Simulink's parallel form) and Table II:

    u = Kp x + Ki/s x + Kd N s/(s + N) x
      = Kp x + Ki z_i + Kd N (x - z_f),   z_i' = x,   z_f' = N (x - z_f)

Two blocks per joint: on the position error q_i - q_di (block q<i>) and on the velocity error
qd_i - qd_di (block qd<i>); joint i's torque is the sum of its two blocks.  As a law block
(docs/design.md §3; Kp_q = (Kp of q1..qn), ..., `*` per joint; the states z_i, z_f of block q<i> are
pid_q<i>_int, pid_q<i>_filt):

```law PID
e = q - q_d
edot = qd - qd_d
u_q = Kp_q * e + Ki_q * pid_q_int + Kd_q * N_q * (e - pid_q_filt)
u_qd = Kp_qd * edot + Ki_qd * pid_qd_int + Kd_qd * N_qd * (edot - pid_qd_filt)
tau = u_q + u_qd
pid_q_int_dot = e
pid_q_filt_dot = N_q * (e - pid_q_filt)
pid_qd_int_dot = edot
pid_qd_filt_dot = N_qd * (edot - pid_qd_filt)
```

The gains are negative because the error is measured minus desired.  Table II gives the paper's four
blocks of the RR arm; a robot of another n has no default (the scenario must state the 2n blocks).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from typing import Literal

from pydantic import Field, ValidationInfo, model_validator

from rrarm.model.spec_robot import default_robot, robot_of
from rrarm.model.spec_types import Number, Spec
from rrarm.control import certified
from rrarm.control.base import trajectory_desired
from rrarm.control.model_reference import ModelReference, ModelReferenceSpec, certified_model_reference
from rrarm.control.registry import Certificate, ControllerEntry, register_controller


@dataclass(frozen=True)
class PIDBlock:
    Kp: float
    Ki: float
    Kd: float
    N: float
    parametric: ClassVar[bool] = True

    def tf(self):
        """C(s) as a control.TransferFunction (without the filter factor when Kd = 0)."""
        import control
        s = control.tf("s")
        C = self.Kp + self.Ki / s
        if self.Kd:
            C = C + self.Kd * self.N * s / (s + self.N)
        return C

    def output(self, x, z_int, z_filt):
        """(u, z_int', z_filt')."""
        return (self.Kp * x + self.Ki * z_int + self.Kd * self.N * (x - z_filt), x, self.N * (x - z_filt))


# Table II of the paper.
TABLE_II = {
    "q1": PIDBlock(-37.81, -78.28, -4.541, 974.0),
    "q2": PIDBlock(-32.93, -67.78, -3.955, 921.0),
    "qd1": PIDBlock(-2.00, -315.0, 0.0, 100.0),
    "qd2": PIDBlock(-1.882, -98.42, 0.0, 100.0),
}
BLOCKS = ("q1", "q2", "qd1", "qd2")


def block_names(n: int) -> tuple:
    """q1..qn, qd1..qdn: the blocks of an n-joint PID, in the order of its states."""
    return tuple(f"q{i + 1}" for i in range(n)) + tuple(f"qd{i + 1}" for i in range(n))


@dataclass(frozen=True)
class PID:
    blocks: dict            # q1..qn, qd1..qdn -> PIDBlock (n = 2: BLOCKS, Table II)
    name: ClassVar[str] = "pid"
    parametric: ClassVar[bool] = True

    def __post_init__(self):
        if set(self.blocks) != set(block_names(self.n)):
            raise ValueError(f"PID blocks must be {' '.join(block_names(self.n))}, got {' '.join(self.blocks)}")

    @property
    def n(self) -> int:
        return len(self.blocks) // 2

    @property
    def n_states(self) -> int:
        return 2 * len(self.blocks)       # (integrator, derivative filter) per block

    def initial_state(self):
        return np.zeros(self.n_states)

    def state_names(self):
        return [f"pid_{b}_{k}" for b in block_names(self.n) for k in ("int", "filt")]

    def law(self, t, q, qd, xc, ref):
        n = self.n
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        tau = [0] * n
        xc_dot = []
        for k, b in enumerate(block_names(n)):
            j = k % n                     # joint of the block; the q blocks come first
            u, di, df = self.blocks[b].output(e[j] if k < n else edot[j], xc[2 * k], xc[2 * k + 1])
            tau[j] = tau[j] + u
            xc_dot += [di, df]
        return ca.vertcat(*tau), ca.vertcat(*xc_dot)

    desired = staticmethod(trajectory_desired)


def certified_law(c: PID, t, q, qd, xc, sig):
    # eq. 27 with Table II's blocks: block q<i> on e_i = q_i - q_di, block qd<i> on edot_i = qd_i - qd_di,
    # joint i's torque the sum of its two blocks; states per block (integrator, filter) in the order
    # q1..qn, qd1..qdn (the state names pid_<block>_int, pid_<block>_filt)
    n = len(q)
    e, edot = certified.errors(q, qd, sig)
    tau, xc_dot = np.zeros(n), []
    for k, (name, x) in enumerate([(f"q{i + 1}", e[i]) for i in range(n)] +
                                  [(f"qd{i + 1}", edot[i]) for i in range(n)]):
        b = c.blocks[name]
        u, z_int_dot, z_filt_dot = certified.pid_block(float(b.Kp), float(b.Ki), float(b.Kd), float(b.N),
                                                       x, xc[2 * k], xc[2 * k + 1])
        tau[k % n] += u
        xc_dot += [z_int_dot, z_filt_dot]
    return tau, np.array(xc_dot)


PID.certified_law = staticmethod(certified_law)


# -- the scenario side --------------------------------------------------------------------------
class PIDBlockSpec(Spec):
    Kp: Number
    Ki: Number
    Kd: Number
    N: Number = Field(gt=0)


def pid_blocks(gains: dict, robot) -> dict:
    """The 2n blocks q1..qn, qd1..qdn: Table II fills the missing ones for 2 joints; on another
    robot all must be given (Table II is tuned for the paper's arm)."""
    names = block_names(robot.n)
    for key in gains:
        if key not in names:
            raise ValueError(f"gains.{key}: not a block of robot {robot.name} (blocks: {' '.join(names)})")
    missing = [k for k in names if k not in gains]
    if missing and robot.n != 2:
        raise ValueError(f"gains.{missing[0]}: required for robot {robot.name} (Table II's defaults are for the "
                         f"paper's 2 joints; give {' '.join(names)})")
    return {k: PIDBlock(**gains[k].model_dump()) if k in gains else TABLE_II[k] for k in names}


class PIDGains(Spec):
    gains: dict[str, PIDBlockSpec] = Field(default_factory=dict, description="blocks q1..qn, qd1..qdn; default "
                                           "Table II for 2 joints, required for other robots")

    @model_validator(mode="after")
    def _blocks(self, info: ValidationInfo):
        pid_blocks(self.gains, robot_of(info))
        return self

    def pid(self, robot=None) -> PID:
        return PID(pid_blocks(self.gains, robot or default_robot()))


class PIDSpec(PIDGains, ModelReferenceSpec):
    type: Literal["pid"]

    def build(self, plant, robot=None):
        return self.wrap(self.pid(robot))


def certificate(c, plant) -> Certificate:
    if not plant.robot:                # the linear plant of eq. 25: its closed-loop poles
        return Certificate("linear_pid_loop")
    return Certificate(title="PID on the nonlinear arm",
                       notes=("the paper gives no Lyapunov certificate for PID on the arm; "
                              "local stability by linearization is not checked",))


def examples(n: int, plant) -> list[dict]:
    """Table II on 2 joints; on n joints one block of Table II's joint 1 for every block."""
    if n == 2:
        return [{}]
    return [{"gains": {b: dict(vars(TABLE_II[b[:-1] + "1"])) for b in block_names(n)}}]


register_controller(ControllerEntry("pid", ModelReference, PIDSpec, space="joint", consumes=("r",),
                                    plant_spaces=("joint",), needs_robot=False, certificate=certificate,
                                    certified_law=certified_model_reference, exportable=True, examples=examples,
                                    comparison_role="pid"))
