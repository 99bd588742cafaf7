"""The controllers' laws as their docstrings state them, read and evaluated in NumPy.

Each law of rrarm/control/ is written once, in its module's docstring, as a fenced block

    ```law CLASS [if CONDITION]
    NAME = EXPRESSION          # comment
    ...
    ```

(docs/design.md §3, "Law blocks", gives the notation; docs/design.md carries the same blocks).  This
module finds the blocks, and evaluates the one that applies to a built controller -- the first whose
condition holds, else the one without a condition -- at a state (t, q, qd, xc) and the reference's
signals, with a fixed vocabulary of symbols bound to NumPy: nothing of the law under test is called,
only the controller's public fields and its belief's numeric functions (H, C, G, D, Y, the task
functions).  A block must assign ``tau`` and ``G_dot`` for every group G of the controller's own
states (state names with their index removed: theta_hat1.. -> theta_hat, pid_q1_int.. -> pid_q_int,
k_x1_1.. -> k_x1), and the derivatives of a wrapped law's states by name (inner_dot, part1_dot..).
"""
from __future__ import annotations

import ast
import importlib
import operator
import pkgutil
import re
from dataclasses import dataclass

import numpy as np
import scipy.linalg

FENCE = re.compile(r"^```law (\w+)(?: if (.+?))?\n(.*?)^```$", re.M | re.S)


class LawError(ValueError):
    """A block that does not parse, names an unknown symbol, or leaves an output unassigned."""


@dataclass(frozen=True)
class LawBlock:
    cls: str                  # the law's class name
    condition: str | None     # when the block applies (an expression of the vocabulary)
    text: str                 # the block's lines, as written
    source: str               # the module whose docstring holds it

    def fenced(self) -> str:
        """The block as it is written in a docstring or in docs/design.md."""
        head = f"```law {self.cls}" + (f" if {self.condition}" if self.condition else "")
        return f"{head}\n{self.text}```"


def blocks_in(text: str, source: str = "") -> list[LawBlock]:
    return [LawBlock(cls, cond or None, body, source) for cls, cond, body in FENCE.findall(text or "")]


def documented_blocks() -> list[LawBlock]:
    """The law blocks of every module docstring of rrarm.control."""
    import rrarm.control as package
    out = []
    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"rrarm.control.{info.name}")
        out += blocks_in(module.__doc__, module.__name__)
    return out


# -- the notation: ^T, ^-1, ^-T, ^+ and ^k as calls, then Python's expression grammar ----------------
POSTFIX = {"-T": "transpose(inv({}))", "-1": "inv({})", "T": "transpose({})", "+": "pos({})"}


def _operand_start(src: str, end: int) -> int:
    """Where the operand that ends at `end` begins: a name, a number, or a bracketed group, with the
    calls and indexing attached to it (x(q)[0], exp(S(r)), (J @ J^T))."""
    k = end
    while True:
        if k > 0 and src[k - 1] in ")]":
            depth, k = 0, k - 1
            while True:
                depth += {")": 1, "]": 1, "(": -1, "[": -1}.get(src[k], 0)
                if depth == 0:
                    break
                k -= 1
                if k < 0:
                    raise LawError(f"unbalanced brackets before ^ in {src!r}")
        while k > 0 and (src[k - 1].isalnum() or src[k - 1] in "_."):
            k -= 1
        if k == end or not (k > 0 and src[k - 1] in ")]"):
            break
    if k == end:
        raise LawError(f"^ without an operand in {src!r}")
    return k


def rewrite(src: str) -> str:
    """X^T -> transpose(X), X^-1 -> inv(X), X^-T -> transpose(inv(X)), X^+ -> pos(X), X^2 -> (X)**2."""
    out, i = src, 0
    while (k := out.find("^", i)) >= 0:
        m = re.match(r"\^(-T|-1|T|\+|\d+)", out[k:])
        if not m:
            raise LawError(f"unknown exponent after ^ in {src!r} (^T, ^-1, ^-T, ^+ or ^k)")
        start = _operand_start(out, k)
        operand, suffix = out[start:k], m.group(1)
        new = POSTFIX[suffix].format(operand) if suffix in POSTFIX else f"({operand})**{suffix}"
        out = out[:start] + new + out[k + len(m.group()):]
        i = start + len(new)
    return out


def statements(block: LawBlock) -> list[tuple[str, ast.stmt]]:
    """(line, statement) per line of the block; comments and blank lines dropped."""
    out = []
    for line in block.text.splitlines():
        code = line.split("#", 1)[0].strip()
        if not code:
            continue
        try:
            (stmt,) = ast.parse(rewrite(code)).body
        except (SyntaxError, ValueError) as exc:
            raise LawError(f"{block.cls}: cannot read {line.strip()!r}: {exc}") from None
        if not isinstance(stmt, ast.Assign) or len(stmt.targets) != 1:
            raise LawError(f"{block.cls}: {line.strip()!r} is not one assignment NAME = EXPRESSION")
        out.append((line.strip(), stmt))
    return out


# -- the vocabulary -------------------------------------------------------------------------------------
class Identity:
    """I: the identity of whatever size the expression it meets has (s I)."""

    __array_ufunc__ = None              # numpy defers to the methods below

    def __init__(self, scale=1.0):
        self.scale = scale

    def _matrix(self, other):
        return self.scale * np.eye(np.shape(other)[0])

    def __mul__(self, k):
        return Identity(self.scale * k)

    __rmul__ = __mul__

    def __truediv__(self, k):
        return Identity(self.scale / k)

    def __neg__(self):
        return Identity(-self.scale)

    def __add__(self, other):
        return self._matrix(other) + other

    __radd__ = __add__

    def __sub__(self, other):
        return self._matrix(other) - other

    def __rsub__(self, other):
        return other - self._matrix(other)

    def __matmul__(self, other):
        return self.scale * np.asarray(other)

    __rmatmul__ = __matmul__


def _skew(a):
    a = np.ravel(a)
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _lyap(A, Q):
    # A^T P + P A = -Q by vectorisation (column-major vec): (I (x) A^T + A^T (x) I) vec P = -vec Q
    A, Q = np.asarray(A, float), np.asarray(Q, float)
    k = A.shape[0]
    M = np.kron(np.eye(k), A.T) + np.kron(A.T, np.eye(k))
    return np.linalg.solve(M, -Q.flatten(order="F")).reshape((k, k), order="F")


MATH = {
    "inv": np.linalg.inv, "transpose": lambda a: np.asarray(a).T, "pos": lambda a: np.maximum(a, 0.0),
    "sqrt": np.sqrt, "abs": np.abs, "det": np.linalg.det, "trace": np.trace, "S": _skew,
    "vee": lambda W: np.array([W[2, 1], W[0, 2], W[1, 0]]), "exp": scipy.linalg.expm,
    "stack": lambda *parts: np.concatenate([np.ravel(np.asarray(p, float)) for p in parts]),
    "lyap": _lyap, "I": Identity(),
}
GAINS = ("K_P", "K_D", "lam", "Gamma", "gamma", "Q", "k_e", "wall_x", "phi_d", "orientation_d", "friction",
         "gravity_compensation")
REFERENCE_MODEL = ("a_m1", "a_m0", "b_m")
PID_GAINS = ("Kp", "Ki", "Kd", "N")
SIGNALS = ("q_d", "qd_d", "qdd_d", "r", "x_d", "xd_d", "xdd_d", "f_d", "fd_d", "fdd_d", "f_e", "fd_e", "y_d")


def _number(v):
    if v is None or isinstance(v, (bool, np.bool_)):
        return v
    a = np.asarray(v, float)
    return float(a) if a.ndim == 0 else a


def belief(c):
    """The controller's belief as a numeric Robot (rrarm.model.arm.as_robot of its `model`)."""
    from rrarm.model.arm import as_robot
    return as_robot(c.model)


def det_scale(robot) -> float:
    """The manifest's det_scale: a number, or the parameters whose product it is (docs/design.md §6)."""
    scale = robot.manifest["task"]["det_scale"]
    return float(scale) if isinstance(scale, (int, float)) else float(np.prod([robot.parameters[k] for k in scale]))


def state_group(name: str) -> str:
    """theta_hat12 -> theta_hat, pid_qd1_filt -> pid_qd_filt, k_x1_2 -> k_x1, m_hat -> m_hat."""
    return re.sub(r"\d+(?=\D*$)", "", name, count=1).rstrip("_").replace("__", "_")


def subcontrollers(c) -> list[tuple[str, object]]:
    """(name, law) of the laws a controller wraps, whose states follow its own: inner, part1.."""
    if hasattr(c, "inner"):
        return [("inner", c.inner)]
    if hasattr(c, "parts"):
        return [(f"part{k + 1}", p) for k, p in enumerate(c.parts)]
    return []


def own_groups(c) -> dict[str, list[int]]:
    """{group: indices into xc} of the controller's own states, in the order of its state names."""
    names = list(c.state_names())
    own = len(names) - sum(sub.n_states for _, sub in subcontrollers(c))
    groups: dict[str, list[int]] = {}
    for k, name in enumerate(names[:own]):
        groups.setdefault(state_group(name), []).append(k)
    return groups


def sub_states(c, xc) -> list[tuple[str, object, np.ndarray]]:
    """(name, law, its slice of xc) of the laws c wraps; their states follow c's own, in order."""
    subs = subcontrollers(c)
    k, out = len(xc) - sum(sub.n_states for _, sub in subs), []
    for name, sub in subs:
        out.append((name, sub, xc[k:k + sub.n_states]))
        k += sub.n_states
    return out


def vocabulary(c, t, q, qd, xc, sig, blocks) -> dict:
    """Symbol -> value for controller c at (t, q, qd, xc) and the signals sig (numbers); the laws it
    wraps (inner, part(k), opspace) are read from `blocks` too."""
    env = dict(MATH)
    q, qd, xc = (np.asarray(v, float) for v in (q, qd, xc))
    env.update(t=float(t), q=q, qd=qd)
    for key in SIGNALS:
        if key in sig:
            value = np.ravel(np.asarray(sig[key], float))
            env[key] = float(value[0]) if value.size == 1 else value
    for key in GAINS:
        env[key] = _number(getattr(c, key, None))
    for key in REFERENCE_MODEL:                      # a LinearMRAC's own, a ModelReference's W_m (`model`)
        holder = c if hasattr(c, key) else getattr(c, "model", None)
        if hasattr(holder, key):
            env[key] = float(getattr(holder, key))
    damping = getattr(c, "damping", None)
    if damping is not None:
        env.update(w0=float(damping.w0), mu_max=float(damping.mu_max))
    blocks_of_pid = getattr(c, "blocks", None)
    if blocks_of_pid is not None:                    # the PID's blocks q1..qn and qd1..qdn as vectors
        n = len(blocks_of_pid) // 2
        for kind in ("q", "qd"):
            for gain in PID_GAINS:
                env[f"{gain}_{kind}"] = np.array([float(getattr(blocks_of_pid[f"{kind}{i + 1}"], gain))
                                                  for i in range(n)])
    if hasattr(c, "model") and not hasattr(c.model, "a_m1"):      # a belief robot (not W_m)
        r = belief(c)
        env.update(H=r.H, C=r.C, G=r.G, D=r.D, Y=r.Y, Y_friction=r.Y_friction)
        if "refused" not in r.manifest.get("task", {"refused": "none"}):
            env.update(x=r.task_x, J=r.task_J, Jdot=r.task_Jdot, det_scale=det_scale(r))
            if r.has("pose"):
                env["pose"] = r.pose
    names = list(c.state_names())
    for group, idx in own_groups(c).items():
        scalar = len(idx) == 1 and not re.search(r"\d", names[idx[0]])       # m_hat, a_hat
        env[group] = float(xc[idx[0]]) if scalar else xc[idx]
    subs = sub_states(c, xc)
    if hasattr(c, "inner"):
        (_, inner, part), = subs
        env["inner"] = lambda q_d, qd_d, qdd_d: evaluate(
            inner, t, q, qd, part, {**sig, "q_d": q_d, "qd_d": qd_d, "qdd_d": qdd_d}, blocks=blocks)
    if hasattr(c, "parts"):
        env["part"] = lambda k: evaluate(subs[int(k) - 1][1], t, q, qd, subs[int(k) - 1][2], sig, blocks=blocks)
    if getattr(c, "wall_x", None) is not None:      # force on a wall: the operational-space law on its fields
        env["opspace"] = lambda x_d, xd_d, xdd_d: evaluate(
            c, t, q, qd, xc, {**sig, "x_d": x_d, "xd_d": xd_d, "xdd_d": xdd_d}, cls="OperationalSpace",
            blocks=blocks)
    return env


# -- the evaluator ----------------------------------------------------------------------------------------
BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
          ast.MatMult: operator.matmul, ast.Pow: operator.pow}
COMPARE = {ast.Lt: np.less, ast.LtE: np.less_equal, ast.Gt: np.greater, ast.GtE: np.greater_equal,
           ast.Eq: np.equal, ast.NotEq: np.not_equal, ast.Is: lambda a, b: a is b,
           ast.IsNot: lambda a, b: a is not b}


def _index(node, env):
    if isinstance(node, ast.Slice):
        return slice(*(None if n is None else int(_eval(n, env)) for n in (node.lower, node.upper, node.step)))
    if isinstance(node, ast.Tuple):
        return tuple(_index(e, env) for e in node.elts)
    return int(_eval(node, env))


def _eval(node, env):
    if isinstance(node, ast.Constant) and (node.value is None or isinstance(node.value, (int, float))):
        return node.value
    if isinstance(node, ast.Name):
        if node.id not in env:
            raise LawError(f"unknown symbol {node.id!r}")
        return env[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in BINARY:
        return BINARY[type(node.op)](_eval(node.left, env), _eval(node.right, env))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _eval(node.operand, env)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        f = _eval(node.func, env)
        if not callable(f):
            raise LawError(f"{node.func.id!r} is a value here, not a function")
        return f(*(_eval(a, env) for a in node.args))
    if isinstance(node, ast.Subscript):
        return np.asarray(_eval(node.value, env))[_index(node.slice, env)]
    if isinstance(node, ast.List):
        return np.array([_eval(e, env) for e in node.elts], dtype=float)
    if isinstance(node, ast.IfExp):
        return _eval(node.body, env) if bool(_eval(node.test, env)) else _eval(node.orelse, env)
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in COMPARE:
        return bool(COMPARE[type(node.ops[0])](_eval(node.left, env), _eval(node.comparators[0], env)))
    raise LawError(f"not in the notation of law blocks: {ast.unparse(node)!r}")


def run(block: LawBlock, env: dict) -> dict:
    """Execute the block's assignments in env (a copy); the names it assigned, with their values."""
    env, assigned = dict(env), {}
    for line, stmt in statements(block):
        try:
            value = _eval(stmt.value, env)
        except LawError as exc:
            raise LawError(f"{block.cls}: {line!r}: {exc}") from None
        target = stmt.targets[0]
        names = [target] if isinstance(target, ast.Name) else list(getattr(target, "elts", []))
        if not names or not all(isinstance(n, ast.Name) for n in names):
            raise LawError(f"{block.cls}: {line!r}: assign to a name or a tuple of names")
        values = [value] if isinstance(target, ast.Name) else list(value)
        if len(values) != len(names):
            raise LawError(f"{block.cls}: {line!r}: {len(names)} names, {len(values)} values")
        for n, v in zip(names, values):
            env[n.id] = assigned[n.id] = v
    return assigned


def applicable(c, blocks: list[LawBlock], cls: str | None = None) -> LawBlock:
    """The block of c's class (or `cls`) whose condition holds, else the one without a condition."""
    name = cls or type(c).__name__
    mine = [b for b in blocks if b.cls == name]
    if not mine:
        raise LawError(f"no law block for {name}")
    env = vocabulary(c, 0.0, np.zeros(1), np.zeros(1), np.zeros(c.n_states), {}, blocks)
    for block in [b for b in mine if b.condition]:
        (_, stmt), = statements(LawBlock(name, None, f"_ = {block.condition}\n", block.source))
        if bool(_eval(stmt.value, env)):
            return block
    plain = [b for b in mine if not b.condition]
    if len(plain) != 1:
        raise LawError(f"{name}: {len(plain)} law blocks without a condition (one is the default)")
    return plain[0]


_DOCUMENTED: list[LawBlock] = []


def evaluate(c, t, q, qd, xc, sig, cls: str | None = None, blocks: list[LawBlock] | None = None):
    """(tau, xc_dot) of controller c by the law block that applies to it (of `blocks`, default the
    docstrings'); flat float arrays.  cls: the block of another class on c's fields (opspace)."""
    if blocks is None:
        if not _DOCUMENTED:
            _DOCUMENTED.extend(documented_blocks())
        blocks = _DOCUMENTED
    block = applicable(c, blocks, cls)
    out = run(block, vocabulary(c, t, q, qd, xc, sig, blocks))
    groups = own_groups(c)
    wanted = ["tau", *(f"{g}_dot" for g in groups), *(f"{name}_dot" for name, _ in subcontrollers(c))]
    missing = [w for w in wanted if w not in out]
    if missing:
        raise LawError(f"{block.cls}: the block assigns no {', '.join(missing)}")
    xc_dot = np.zeros(len(np.asarray(xc)))
    for name, idx in [*((f"{g}_dot", i) for g, i in groups.items()),
                      *((f"{name}_dot", part) for name, _, part in sub_states(c, np.arange(len(xc_dot))))]:
        value = np.ravel(np.asarray(out[name], float))
        if value.size != len(idx):
            raise LawError(f"{block.cls}: {name} has {value.size} entries, the states {len(idx)}")
        xc_dot[idx] = value
    return np.ravel(np.asarray(out["tau"], float)), xc_dot
