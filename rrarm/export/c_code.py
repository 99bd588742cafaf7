"""The arithmetic of an exported controller as plain C99: CasADi's generated code of the step and
init Functions (SX: straight-line scalar code on caller-provided work arrays, no CasADi runtime),
kept to what the library calls and made clean under -std=c99 -Wall -Wextra -Werror -pedantic.

From CasADi's output (casadi 3.8.2, pinned) it keeps the helper functions it emits (casadi_sq,
casadi_fmin, ...; made static), the evaluation bodies `static int casadi_fN(arg, res, iw, w, mem)`
(each marks its parameters used) and their one-line signature comments, and drops the symbol-export
and prefix machinery, the generic entry points (checkout, sparsity, names) and their tables.  Each
body is then called from a named wrapper:

    int PREFIX_math_step(const double **arg, double **res, long long *iw, double *w);
    int PREFIX_math_init(const double **arg, double **res, long long *iw, double *w);
"""
from __future__ import annotations

import re

import casadi as ca

_BODY = re.compile(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, "
                   r"casadi_real\* w, int mem\) \{$")
_HELPER = re.compile(r"^casadi_real (casadi_\w+)\(")
_SIGNATURE = re.compile(r"^/\* (\w+):\(.*\)->\(.*\) \*/$")


def _blocks(text: str) -> list[list[str]]:
    """Top-level pieces of a C file: a function (its first line to the closing '}' at column 0),
    or one line (a declaration, a comment, a preprocessor line)."""
    out, current = [], None
    for line in text.splitlines():
        if current is not None:
            current.append(line)
            if line == "}":
                out.append(current)
                current = None
        elif line.endswith("{") and not line.startswith(("#", "/*", " ")):
            current = [line]
        elif line.strip():
            out.append([line])
    if current is not None:
        raise ValueError("unterminated function in CasADi's generated code")
    return out


def generated_math(functions: dict, prefix: str) -> tuple[str, dict]:
    """(C source, work sizes) of the Functions {role: Function}: the source defines
    PREFIX_math_<role>(arg, res, iw, w) for each; sizes[role] = (sz_arg, sz_res, sz_iw, sz_w)."""
    cg = ca.CodeGenerator(f"{prefix}_math.c", {"prefix": f"{prefix}_cg_"})
    for role, f in functions.items():
        cg.add(ca.Function(f"{prefix}_cg_{role}", f.sx_in(), f.call(f.sx_in()), f.name_in(), f.name_out()))
    kept, bodies, signature = [], {}, None
    for block in _blocks(cg.dump()):
        head = block[0]
        if (m := _SIGNATURE.match(head)) is not None:
            signature = m.group(1)
            continue
        if (m := _BODY.match(head)) is not None:
            if signature is None:
                raise ValueError(f"no signature comment before {m.group(1)} in CasADi's generated code")
            bodies[signature.removeprefix(f"{prefix}_cg_")] = m.group(1)
            kept.append("\n".join([head, "  (void)arg; (void)res; (void)iw; (void)w; (void)mem;", *block[1:]]))
            signature = None
        elif _HELPER.match(head):
            kept.append("static " + "\n".join(block))
    missing = set(functions) - set(bodies)
    if missing:
        raise ValueError(f"CasADi's generated code has no body for {', '.join(sorted(missing))}")
    wrappers = [f"int {prefix}_math_{role}(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w) "
                f"{{\n  return {bodies[role]}(arg, res, iw, w, 0);\n}}" for role in functions]
    sizes = {role: (int(f.sz_arg()), int(f.sz_res()), int(f.sz_iw()), int(f.sz_w())) for role, f in functions.items()}
    return "\n\n".join(kept + wrappers) + "\n", sizes
