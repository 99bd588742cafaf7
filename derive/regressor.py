"""Linear parametrisation  Y(q, qd, qrd, qrdd) theta = H qrdd + C qrd + G (+ D qrd), paper eq. 21.

With the joint terms a description declares (derive/joints.py): the reflected armature
Ia_i = Im_i gear_i^2 is part of H, so theta gains Ia_1..Ia_n (Y: the columns qrdd_i e_i); the
friction regressor appends, after d_1..d_n, Fc_1..Fc_n (columns tanh(qd_i / eps) e_i, the plant's
smooth form at the measured velocity) and offset_1..offset_n (columns e_i).

Two parametrisations (docs/robots.md):
- "paper": the distinct products of physical parameters (below);
- "standard": mass, first moment and inertia about the origin of each link (standard_theta).

theta is the list of distinct products of physical parameters that the dynamics contain; for the
RR arm it is exactly paper eq. 22:
    [m1 lc1^2, m2 L1^2, m2 lc2^2, m2 L1 lc2, I1, I2, m1 lc1 g, m2 L1 g, m2 lc2 g] (+ [d1, d2]).
Y is obtained by rewriting the dynamics in theta and differentiating with respect to theta; it is
never typed by hand, and a product of parameters that the canonical theta list lacks is an error.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .chain import PlanarChain
from .lagrange import Dynamics


@dataclass(frozen=True)
class Regressor:
    theta_expr: tuple      # theta_k as a product of physical parameters
    theta: sp.Matrix       # (p, 1) symbols theta1..thetap standing for theta_expr
    Y: sp.Matrix           # (n, p) regressor in q, qd, qrd, qrdd
    qrd: sp.Matrix
    qrdd: sp.Matrix
    friction: bool
    names: tuple = ()      # short names of theta (theta1.. for eq. 22; m1 mx1 Izz1.. standard)
    kind: str = "paper"    # "paper" (eq. 22 products) | "standard" (inertial parameters per link)


def canonical_theta(chain: PlanarChain, friction: bool = False) -> list:
    """The parameter products of a planar chain in a fixed order that reproduces eq. 22 for RR:
    inertial products per link (squares L_1^2..L_{i-1}^2, lc_i^2, then cross terms L_a L_b, L_a lc_i),
    then the inertias I_i, then the gravity products per link (m_i L_a g, m_i lc_i g), then d_i."""
    m, L, lc, I, g = chain.m, chain.L, chain.lc, chain.I, chain.g
    inertial, gravity = [], []
    for i in range(chain.n):
        lengths = [*L[:i], lc[i]]
        inertial += [m[i] * r**2 for r in lengths]
        inertial += [m[i] * lengths[a] * lengths[b] for a in range(len(lengths)) for b in range(a + 1, len(lengths))]
        gravity += [m[i] * r * g for r in lengths]
    return inertial + list(I) + gravity + (list(chain.d) if friction else [])


def derive_regressor(dyn: Dynamics, friction: bool = False, theta_expr: list | None = None) -> Regressor:
    chain = dyn.chain
    qrd, qrdd = chain.vector("qrd"), chain.vector("qrdd")
    tau_r = dyn.H * qrdd + dyn.C * qrd + dyn.G
    if friction:
        tau_r += dyn.D * qrd
    theta_expr = list(theta_expr if theta_expr is not None else canonical_theta(chain, friction))
    theta = sp.Matrix(sp.symbols(f"theta1:{len(theta_expr) + 1}", real=True))
    index = {sp.Mul(*sorted(e.as_ordered_factors(), key=str)): k for k, e in enumerate(theta_expr)}
    physical = chain.parameters

    def in_theta(expr):
        # Split each term into (parameter product) x (function of the state) and swap the
        # product for its theta symbol.
        out = sp.S.Zero
        for term in sp.Add.make_args(sp.expand(expr)):
            state_part, param_part = term.as_independent(*physical, as_Add=False)
            key = sp.Mul(*sorted(param_part.as_ordered_factors(), key=str))
            if key not in index:
                raise ValueError(f"parameter product {param_part} is not in theta {theta_expr}")
            out += state_part * theta[index[key]]
        return out

    tau_theta = tau_r.applyfunc(in_theta)
    Y = tau_theta.jacobian(theta)
    names = tuple(str(t) for t in theta)
    return Regressor(tuple(theta_expr), theta, Y, qrd, qrdd, friction, names, "paper")


def standard_theta(chain: PlanarChain) -> tuple[list, list]:
    """The standard inertial parameters of each link with its geometry and gravity known (as in
    Pinocchio's and SymPyBotics' regressors, restricted to the plane and to centres of mass on
    the link axes): mass m_i, first moment mx_i = m_i lc_i, inertia about the link origin
    Izz_i = I_i + m_i lc_i^2.  Returns (expressions in the physical parameters, names)."""
    exprs, names = [], []
    for i in range(chain.n):
        m, lc, inertia = chain.m[i], chain.lc[i], chain.I[i]
        exprs += [m, m * lc, inertia + m * lc**2]
        names += [f"m{i + 1}", f"mx{i + 1}", f"Izz{i + 1}"]
    if chain.Im:                           # the reflected armature, after the links' parameters
        exprs += [chain.Im[i] * chain.gear[i] ** 2 for i in range(chain.n)]
        names += [f"Ia{i + 1}" for i in range(chain.n)]
    return exprs, names


def derive_standard_regressor(dyn: Dynamics) -> Regressor:
    """Y with Y theta = H qrdd + C qrd + G over the standard parameters (standard_theta); Y
    depends on the state and on the known geometry L_i and g, not on m, lc, I.

    The dynamics are linear in (m_i, mx_i, Izz_i): substituting I_i = Izz_i - m_i lc_i^2 cancels
    every m_i lc_i^2, and then lc_i = mx_i / m_i leaves products m_i mx_i / m_i = mx_i only."""
    chain = dyn.chain
    qrd, qrdd = chain.vector("qrd"), chain.vector("qrdd")
    exprs, names = standard_theta(chain)
    mx = sp.symbols(f"mx1:{chain.n + 1}", real=True)
    Izz = sp.symbols(f"Izz1:{chain.n + 1}", real=True)
    Ia = sp.symbols(f"Ia1:{chain.n + 1}", real=True) if chain.Im else ()
    tau_r = dyn.H * qrdd + dyn.C * qrd + dyn.G
    sub_I = {chain.I[i]: Izz[i] - chain.m[i] * chain.lc[i] ** 2 for i in range(chain.n)}
    sub_I.update({chain.Im[i]: Ia[i] / chain.gear[i] ** 2 for i in range(len(Ia))})
    sub_lc = {chain.lc[i]: mx[i] / chain.m[i] for i in range(chain.n)}
    tau_std = tau_r.applyfunc(lambda e: sp.expand(sp.expand(e.xreplace(sub_I)).xreplace(sub_lc)))
    standard = [s for i in range(chain.n) for s in (chain.m[i], mx[i], Izz[i])] + list(Ia)
    theta = sp.Matrix(sp.symbols(f"theta1:{len(standard) + 1}", real=True))
    tau_theta = tau_std.xreplace(dict(zip(standard, theta)))
    Y = tau_theta.jacobian(theta)
    left = set().union(*(e.free_symbols for e in Y)) & {*chain.m, *chain.lc, *chain.I, *mx, *Izz, *Ia, *chain.Im,
                                                        *chain.gear}
    if left:
        raise ArithmeticError(f"the dynamics are not linear in the standard parameters: Y still has {sorted(map(str, left))}")
    return Regressor(tuple(exprs), theta, Y, qrd, qrdd, False, tuple(names), "standard")


def with_friction(reg: Regressor, dyn: Dynamics) -> Regressor:
    """The regressor of H qrdd + C qrd + G + D qrd + F over theta followed by d_1..d_n (and the
    declared Fc_1..Fc_n, offset_1..offset_n): the columns of Y are kept and d(D qrd + F)/d(d, Fc,
    offset) = [diag(qrd), diag(tanh(qd / eps)), E] is appended (the rest does not depend on them)."""
    if reg.friction:
        return reg
    c = dyn.chain
    d = [*c.d, *c.Fc, *c.offset]
    n_theta = len(reg.theta_expr)
    theta = sp.Matrix(sp.symbols(f"theta1:{n_theta + len(d) + 1}", real=True))
    Y = reg.Y.row_join((dyn.D * reg.qrd + dyn.F).jacobian(sp.Matrix(d)))
    names = (*reg.names, *(str(s) for s in d)) if reg.kind == "standard" else tuple(str(t) for t in theta)
    return Regressor((*reg.theta_expr, *d), theta, Y, reg.qrd, reg.qrdd, True, names, reg.kind)

