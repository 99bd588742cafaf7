"""SymPy expressions -> CasADi SX, after common-subexpression elimination.

PyDy-style guard: before emitting, every free symbol of the expressions must be one of the
function's arguments; the error names the ones that are missing.
"""
from __future__ import annotations

import casadi as ca
import sympy as sp

_FUNCS = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.tanh: ca.tanh, sp.exp: ca.exp, sp.log: ca.log,
          sp.sqrt: ca.sqrt, sp.Abs: ca.fabs}


def check_free_symbols(name: str, exprs, args) -> None:
    allowed = set().union(*(set(a) for a in args))
    free = set().union(*(sp.sympify(e).free_symbols for e in exprs))
    missing = free - allowed
    if missing:
        raise ValueError(f"{name}: expressions use symbols that are not arguments: {sorted(map(str, missing))}")


def to_sx(exprs: list, args: list[list[sp.Symbol]]) -> tuple[list[ca.SX], list[ca.SX]]:
    """Translate sympy expressions into SX on fresh SX inputs, one per argument group.

    Returns (inputs, outputs): inputs[k] is an SX column for args[k]; outputs[i] the SX of exprs[i].
    """
    inputs = [ca.SX.sym(f"a{k}", len(group)) for k, group in enumerate(args)]
    table: dict = {}
    for group, sx in zip(args, inputs):
        for i, s in enumerate(group):
            table[s] = sx[i]
    # Fixed symbol prefix so the CSE (and so the generated C) is deterministic.
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_x"), optimizations="basic")
    for sym, expr in replacements:
        table[sym] = _translate(expr, table)
    return inputs, [_translate(e, table) for e in reduced]


def _translate(expr, table):
    if expr in table:
        return table[expr]
    if expr.is_Integer or expr.is_Rational or expr.is_Float:
        return ca.SX(float(expr))
    if expr.is_Add:
        out = 0
        for a in expr.args:
            out = out + _translate(a, table)
        return out
    if expr.is_Mul:
        out = 1
        for a in expr.args:
            out = out * _translate(a, table)
        return out
    if expr.is_Pow:
        base, exp = expr.args
        b = _translate(base, table)
        if exp == 2:
            return b * b
        if exp == -1:
            return 1 / b
        if exp.is_Integer and exp > 0:
            return ca.constpow(b, int(exp))
        return ca.power(b, _translate(exp, table))
    if expr.func in _FUNCS:
        return _FUNCS[expr.func](*(_translate(a, table) for a in expr.args))
    raise NotImplementedError(f"no CasADi translation for {expr.func}: {expr}")
