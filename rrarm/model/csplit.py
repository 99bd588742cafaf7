"""Split a robot's generated C (<prefix>dynamics.c, one CasADi CodeGenerator file) into one
translation unit per function, so that each function is compiled on its own, when it is first
needed and in parallel with the others (rrarm.model.compiled).

CasADi's file is a preamble (includes, the CASADI_PREFIX macros of its internal symbols, shared
helpers such as casadi_sq, the sparsity patterns casadi_s*), then one block per function (its body
``static int casadi_fK(...)`` after a ``/* name:(inputs)->(outputs) */`` line, and its exported
entry points ``name``, ``name_work``, ...), then the closing of ``extern "C"``.  A unit is the
preamble, one block and the closing, with two changes that keep the units linkable together: its
internal symbols get a prefix of their own (CasADi's CASADI_CODEGEN_PREFIX hook), and the
preamble's exported helpers (``<file>_casadi_version``, ...) are renamed per unit.  The function
bodies are the file's, byte for byte: a unit computes exactly what the whole file computes.

Anything that does not look like that layout (a block that calls another block, no blocks, a
function defined twice) raises UnitError; the caller compiles the whole file then.
"""
from __future__ import annotations

import re

_BLOCK = re.compile(r"^/\* (\w+):\(.*\)->\(.*\) \*/\nstatic int (casadi_f\d+)\(", re.M)
_END = '\n#ifdef __cplusplus\n} /* extern "C" */\n#endif\n'
_EXPORTED = re.compile(r"^CASADI_SYMBOL_EXPORT [\w ]+?\b(\w+)\(", re.M)
_INTERNAL_CALL = re.compile(r"\b(casadi_f\d+)\b")


class UnitError(ValueError):
    """The generated file is not laid out as this module expects."""


def split_units(source: str) -> dict[str, str]:
    """{function name: the C of its own translation unit} for a CasADi-generated file."""
    blocks = list(_BLOCK.finditer(source))
    end = source.rfind(_END)
    if not blocks or end < blocks[-1].start():
        raise UnitError("no function blocks, or no closing extern \"C\" after them")
    preamble = source[: blocks[0].start()]
    exported = _EXPORTED.findall(preamble)
    units = {}
    for m, nxt in zip(blocks, [*blocks[1:], None]):
        name, body_fn = m.group(1), m.group(2)
        block = source[m.start(): nxt.start() if nxt else end]
        if name in units:
            raise UnitError(f"function {name} defined twice")
        calls = set(_INTERNAL_CALL.findall(block)) - {body_fn}
        if calls:
            raise UnitError(f"{name} calls {sorted(calls)} of another block")
        unit_prefix = f"{name}_unit_"        # unique wherever the function's own name is
        head = [f"/* {name}: one function of the generated file (rrarm/model/csplit.py) */",
                "#define CASADI_CODEGEN_PREFIX",
                f"#define CODEGEN_PREFIX {unit_prefix}",
                *(f"#define {sym} {unit_prefix}{sym}" for sym in exported)]
        units[name] = "\n".join(head) + "\n" + preamble + block + _END
    return units
