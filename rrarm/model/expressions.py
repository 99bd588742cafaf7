"""The small arithmetic evaluator of the expressions that data states: the certificates' records
("K_D + D", "-lam", "g*sqrt((L1*m2 + lc1*m1)**2 + ...)", rrarm.stability) and the bounds the
references declare ("abs(amplitude) * (1, abs(omega), omega**2)", rrarm.sim.registry.Bound).

Names, numbers, pi, + - * / ** (NumPy's, so entries of arrays act per entry), a tuple (its items
broadcast and stacked: one row per item), an attribute of a name (``trains.high``), and sqrt, abs,
max, min (max and min of two or more per entry, of one over its entries).  Nothing else: no call
of anything else, no subscript, no comparison.
"""
from __future__ import annotations

import ast
import math
import re

import numpy as np

_FUNCS = {"sqrt": np.sqrt, "abs": np.abs}
_BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide, ast.Pow: np.power}
_CONSTANTS = {"pi": math.pi}


def _extreme(reduce, pairwise):
    def f(*args):
        if len(args) == 1:
            return reduce(args[0])
        out = args[0]
        for a in args[1:]:
            out = pairwise(out, a)
        return out
    return f


_FUNCS.update(max=_extreme(np.max, np.maximum), min=_extreme(np.min, np.minimum))


def parse(text: str) -> ast.Expression:
    """The syntax tree of an expression ("lambda" read as lam, a Python keyword); ValueError when
    it is not one or uses something the evaluator does not take."""
    text = re.sub(r"\blambda\b", "lam", text)
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"not an expression: {text!r} ({exc.msg})") from None
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name) and node.func.id in _FUNCS):
            raise ValueError(f"unsupported call in {text!r}: only {', '.join(_FUNCS)}")
        if isinstance(node, (ast.Subscript, ast.Compare, ast.BoolOp, ast.Lambda, ast.IfExp)):
            raise ValueError(f"unsupported expression {ast.dump(node)} in {text!r}")
    return tree


def evaluate(text: str, names):
    """The value of `text` with `names` (a mapping; KeyError naming a name it does not hold)."""
    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return node.value
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            raise KeyError(node.id)
        if isinstance(node, ast.Attribute):
            return attribute(ev(node.value), node.attr)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS:
            return _FUNCS[node.func.id](*(ev(a) for a in node.args))
        if isinstance(node, ast.Tuple):
            return np.stack(np.broadcast_arrays(*(np.asarray(ev(e), float) for e in node.elts)))
        raise ValueError(f"unsupported expression {ast.dump(node)}")
    return ev(parse(text))


def attribute(value, name: str):
    """value.name, and over a tuple of objects the array of their attributes (``trains.high``)."""
    if isinstance(value, (tuple, list)):
        return np.array([float(getattr(v, name)) for v in value])
    return numeric(getattr(value, name))


def numeric(value):
    """A field as the evaluator's value: numbers and tuples of numbers as floats and arrays; other
    objects (a tuple of dataclasses, a dataclass) as they are, for attribute access."""
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float, np.floating, np.integer)):
        return float(value)
    if isinstance(value, (tuple, list)) and all(isinstance(v, (int, float, np.floating, np.integer)) for v in value):
        return np.asarray(value, float)
    return value


class Fields(dict):
    """The names of an object's attributes as the evaluator reads them (looked up on first use)."""

    def __init__(self, obj):
        super().__init__()
        self.obj = obj

    def __contains__(self, name) -> bool:
        return super().__contains__(name) or hasattr(self.obj, name)

    def __missing__(self, name):
        if not hasattr(self.obj, name):
            raise KeyError(name)
        self[name] = value = numeric(getattr(self.obj, name))
        return value
