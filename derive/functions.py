"""The CasADi Functions emitted for a chain: named inputs and outputs, physical parameters as
the input ``p`` (never baked in).  Output matrices are dense."""
from __future__ import annotations

import casadi as ca
import sympy as sp

from .base_params import BaseParameters
from .lagrange import Dynamics
from .opspace import derive_opspace
from .regressor import Regressor
from .shared import PREFIX, forward_dynamics, forward_dynamics_sc
from .to_casadi import check_free_symbols, to_sx
from .trigfree import sin_cos_symbols, trig_free, wants_twins

def _one_function(name: str, args: dict[str, list], outputs: dict[str, sp.Matrix], prefix: str = PREFIX) -> ca.Function:
    """One Function from sympy matrices: ``args`` maps input names to symbol lists."""
    exprs, shapes = [], []
    for mat in outputs.values():
        mat = sp.Matrix(mat)
        shapes.append(mat.shape)
        exprs += list(mat)                        # row-major
    check_free_symbols(prefix + name, exprs, list(args.values()))
    inputs, flat = to_sx(exprs, list(args.values()))
    outs, k = [], 0
    for rows, cols in shapes:
        block = flat[k:k + rows * cols]
        k += rows * cols
        outs.append(ca.densify(ca.reshape(ca.vertcat(*block), cols, rows).T))
    return ca.Function(prefix + name, inputs, outs, list(args), list(outputs))


def build_functions(dyn: Dynamics, reg: Regressor, reg_friction: Regressor, base: BaseParameters,
                    prefix: str = PREFIX, task=None) -> list[ca.Function]:
    """Every function of a robot.  The regressors take p too: a standard-parameter Y depends on
    the known geometry L_i and g (eq. 22's Y does not, and ignores it)."""
    c = dyn.chain
    q, qd, p = list(c.q), list(c.qd), list(c.parameters)
    qrd, qrdd = list(reg.qrd), list(reg.qrdd)
    theta_of_p = sp.Matrix(reg.theta_expr)
    theta_b_of_p = base.theta_b.subs(dict(zip(reg.theta, reg.theta_expr)))
    qdd = [sp.Symbol(f"qdd{i + 1}") for i in range(c.n)]
    state_r = {"q": q, "qd": qd, "qrd": qrd, "qrdd": qrdd, "p": p}

    s, cq = sin_cos_symbols(c.n)
    twins = wants_twins(c)

    def _function(name, args, outputs):
        f = _one_function(name, args, outputs, prefix)
        if twins and name in BATCH_TWINS:
            sc = {k: sp.Matrix(M).applyfunc(lambda e: trig_free(e, q, s, cq)) for k, M in outputs.items()}
            if all(None not in M for M in sc.values()):
                sc_args = {"q": q, "s": s, "c": cq, **{k: v for k, v in args.items() if k != "q"}}
                sc_funcs.append(_one_function(name + "_sc", sc_args, sc, prefix))
        return f

    sc_funcs: list[ca.Function] = []

    funcs = [
        _function("H", {"q": q, "p": p}, {"H": dyn.H}),
        _function("C", {"q": q, "qd": qd, "p": p}, {"C": dyn.C}),
        _function("G", {"q": q, "p": p}, {"G": dyn.G}),
        _function("D", {"p": p}, {"D": dyn.D}),
        _function("Y", state_r, {"Y": reg.Y}),
        _function("Y_friction", state_r, {"Y": reg_friction.Y}),
        _function("Y_b", state_r, {"Y_b": base.Y_b}),
        _function("theta", {"p": p}, {"theta": theta_of_p}),
        _function("theta_friction", {"p": p}, {"theta": sp.Matrix(reg_friction.theta_expr)}),
        _function("theta_b", {"p": p}, {"theta_b": theta_b_of_p}),
        _function("fk", {"q": q, "p": p}, {"x": dyn.fk}),
        _function("J", {"q": q, "p": p}, {"J": dyn.J}),
        _function("Jdot", {"q": q, "qd": qd, "p": p}, {"Jdot": dyn.Jdot}),
        _function("inverse_dynamics", {"q": q, "qd": qd, "qdd": qdd, "p": p},
                  {"tau": dyn.H * sp.Matrix(qdd) + (dyn.C + dyn.D) * c.qd + dyn.G + dyn.F}),
    ]
    # F(qd, p): Coulomb friction and offsets, only for the robots that declare them (derive/joints.py).
    F = _function("F", {"qd": qd, "p": p}, {"F": dyn.F}) if (c.Fc or c.offset) else None
    funcs.append(forward_dynamics(funcs[0], funcs[1], funcs[2], funcs[3], prefix, F))
    if F is not None:
        funcs.append(F)
    by_name = {f.name().removeprefix(prefix): f for f in sc_funcs}
    if {"H_sc", "C_sc", "G_sc"} <= set(by_name):
        sc_funcs.append(forward_dynamics_sc(by_name["H_sc"], by_name["C_sc"], by_name["G_sc"], funcs[3], prefix, F))
    # Operational space (eq. 13, derive/opspace.py) needs a square tip Jacobian with
    # det J = L1 L2 sin q2: two revolute joints without fixed angles.
    if c.n == 2 and all(c.revolute(i) and c.angles[i] == 0 for i in range(2)):
        op = derive_opspace(dyn, reg)
        xrd, xrdd = list(op.xrd), list(op.xrdd)
        funcs += [
            _function("Mx", {"q": q, "p": p}, {"Mx": op.Mx}),
            _function("Vx", {"q": q, "qd": qd, "p": p}, {"Vx": op.Vx}),
            _function("Gx", {"q": q, "p": p}, {"Gx": op.Gx}),
            _function("Yx", {"q": q, "qd": qd, "xrd": xrd, "xrdd": xrdd, "p": p}, {"Yx": op.Yx}),
        ]
    # Square task coordinates (derive/task.py): the operational-space laws of any robot use these.
    if task is not None:
        funcs += [
            _function("task_x", {"q": q, "p": p}, {"x": task.x}),
            _function("task_J", {"q": q, "p": p}, {"J": task.J}),
            _function("task_Jdot", {"q": q, "qd": qd, "p": p}, {"Jdot": task.Jdot}),
        ]
    return funcs + sc_funcs


# Functions with a trig-free twin <name>_sc(q, s, c, ...) for the batched path (derive/trigfree.py).
BATCH_TWINS = ("H", "C", "G", "Y", "Y_friction", "Y_b", "fk", "J", "Jdot", "inverse_dynamics")
