"""What the planar and the spatial pipelines share (derive/pipeline.py, derive/spatial/pipeline.py):
the per-robot prefix of the function names, and forward dynamics by an LDL^T solve of H."""
from __future__ import annotations

import casadi as ca

PREFIX = "rrarm_"


def robot_prefix(robot: str) -> str:
    """Function names are prefixed per robot (rrarm_rr_H, rrarm_planar3_H): two robots' C symbols
    never clash, so both load into one process."""
    return f"{PREFIX}{robot}_"


def forward_dynamics(H, C, G, D, prefix: str, F=None) -> ca.Function:
    """qdd = H^-1 (tau - C qd - D qd - G - F(qd)), by an LDL^T solve of the symmetric positive
    definite H (no explicit inverse); F the Coulomb friction and offsets of the robots that
    declare them (derive/joints.py), None for the others."""
    n = H.size1_in(0)
    q, qd, tau = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("tau", n)
    p = ca.SX.sym("p", H.size1_in(1))
    rhs = tau - ca.mtimes(C(q, qd, p) + D(p), qd) - G(q, p)
    if F is not None:
        rhs = rhs - F(qd, p)
    Dl, LT, perm = ca.ldl(H(q, p))
    qdd = ca.ldl_solve(rhs, Dl, LT, perm)
    return ca.Function(prefix + "forward_dynamics", [q, qd, tau, p], [qdd], ["q", "qd", "tau", "p"], ["qdd"])


def forward_dynamics_sc(H, C, G, D, prefix: str, F=None) -> ca.Function:
    """forward_dynamics_sc(q, s, c, qd, tau, p): forward_dynamics over the trig-free twins."""
    n = H.size1_in(0)
    q, s, c = ca.SX.sym("q", n), ca.SX.sym("s", n), ca.SX.sym("c", n)
    qd, tau, p = ca.SX.sym("qd", n), ca.SX.sym("tau", n), ca.SX.sym("p", H.size1_in(3))
    rhs = tau - ca.mtimes(C(q, s, c, qd, p) + D(p), qd) - G(q, s, c, p)
    if F is not None:
        rhs = rhs - F(qd, p)
    Dl, LT, perm = ca.ldl(H(q, s, c, p))
    qdd = ca.ldl_solve(rhs, Dl, LT, perm)
    return ca.Function(prefix + "forward_dynamics_sc", [q, s, c, qd, tau, p], [qdd],
                       ["q", "s", "c", "qd", "tau", "p"], ["qdd"])
