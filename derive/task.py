"""Task coordinates of operational-space and force control (paper V.B-V.C) for a planar chain:
as many coordinates as the arm has joints, so that the task Jacobian is square.

    n = 2:  x = (x_tip, y_tip)                     (the paper's arm: the tip position)
    n = 3:  x = (x_tip, y_tip, phi_n)              (tip position and the last link's angle)

phi_n is the absolute angle of the last link (docs/robots.md: the sum of the revolute q_i plus the
fixed angles).  Other n have no square task here (a 4-link planar arm is redundant for these
coordinates, a 1-link arm has fewer joints than the tip has coordinates): `task_space` returns the
reason instead, and the runtime refuses operational-space scenarios on such robots with it.

Singularities.  The laws damp J^-1 near det J = 0 (docs/design.md §6) and need det J measured on a
scale that does not depend on the robot's size: w = |det J| / scale.  det J has the units
m^(k) with k = (position rows) - (prismatic joints) (a prismatic column is dimensionless in the
position rows, a revolute one is metres); the scale is the product of the lengths of the first k
revolute links.  For every chain of revolute joints without fixed angles and n in {2, 3} the
derivation below PROVES det J = L1 L2 sin q2 (so w = |sin q2|, the measure of the paper's arm), and
then the workspace of the task is the two-link annulus of L1, L2 for the tip (n = 2) or for the wrist
x_w = x - L3 (cos phi, sin phi) (n = 3), which rrarm.model.workspace checks exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .lagrange import Dynamics

COORDINATES = {2: ("x", "y"), 3: ("x", "y", "phi")}


@dataclass(frozen=True)
class TaskSpace:
    coordinates: tuple        # names of the task coordinates
    x: sp.Matrix              # (n, 1) task coordinates of q
    J: sp.Matrix              # (n, n) d x / d q
    Jdot: sp.Matrix           # (n, n) time derivative of J along qd
    det_J: sp.Expr            # det J, simplified
    scale: tuple              # parameter names whose product normalises |det J| (w = |det J| / scale)
    workspace: dict | None    # the two-link annulus check (links, wrist offset), or None: numeric check

    def manifest(self) -> dict:
        return {"coordinates": list(self.coordinates), "det_J": str(self.det_J), "det_scale": list(self.scale),
                "workspace": self.workspace}


def refusal(chain) -> str | None:
    """Why the chain has no square task here (None when it has one)."""
    if chain.n not in COORDINATES:
        return (f"the task coordinates are the tip position (2 joints) or the tip position and orientation "
                f"(3 joints); this robot has {chain.n} joint{'' if chain.n == 1 else 's'}")
    if chain.n == 3 and not any(chain.revolute(i) for i in range(3)):
        return "the last link's orientation is constant: no revolute joint (the task Jacobian is singular)"
    return None


def task_space(dyn: Dynamics) -> TaskSpace | None:
    chain = dyn.chain
    if refusal(chain) is not None:
        return None
    n, q, qd = chain.n, chain.q, chain.qd
    rows = [dyn.fk[0], dyn.fk[1]] + ([chain.phi(n - 1)] if n == 3 else [])
    x = sp.Matrix(rows)
    J = x.jacobian(q)
    Jdot = sum((sp.diff(J, q[i]) * qd[i] for i in range(n)), sp.zeros(n, n))
    det = sp.trigsimp(sp.expand_trig(sp.expand(J.det())))
    k = 2 - sum(1 for i in range(n) if not chain.revolute(i))
    revolute_lengths = [chain.L[i] for i in range(n) if chain.revolute(i)]
    scale = tuple(str(s) for s in revolute_lengths[:max(k, 0)])
    workspace = None
    plain = all(chain.revolute(i) and chain.angles[i] == 0 for i in range(n))
    if plain:
        L1, L2 = chain.L[0], chain.L[1]
        # The claim of the module docstring, checked on the derived Jacobian.
        if sp.simplify(det - L1 * L2 * sp.sin(q[1])) != 0:
            raise ArithmeticError(f"det J = {det} is not L1 L2 sin q2")
        det = L1 * L2 * sp.sin(q[1])
        workspace = {"links": [str(L1), str(L2)], "wrist_offset": str(chain.L[2]) if n == 3 else None}
    return TaskSpace(COORDINATES[n], x, J, Jdot, det, scale, workspace)
