"""Plain input reads in CasADi's generated C (docs/design.md, "Generated C: input reads").

CasADi writes every read of an input nonzero as ``a07=arg[1]? arg[1][24] : 0;`` (a null input is
zeros).  Several hundred such conditionals per function split the body into as many basic blocks,
and gcc then no longer pairs the sin and cos of a joint angle into one sincos call in the
Newton-Euler-based functions (G, inverse dynamics, the regressors): compiled from CasADi's text,
the PUMA 560's H, C and G call sin and cos apart for several joints.  Here each function instead
tests each input once, at its top, and reads plainly:

    static const casadi_real rrarm_zeros[25] = {0};
    const casadi_real* rrarm_in1 = arg[1] ? arg[1] : rrarm_zeros;
    ...
    a07=rrarm_in1[24];

A null input still reads as zeros (rrarm_zeros is as long as the largest index read), so a caller
may pass one as before; the arithmetic is CasADi's, statement for statement, and the numbers are
the same to the bit.
"""
from __future__ import annotations

import re

_BODY = re.compile(r"^static int casadi_f\d+\(const casadi_real\*\* arg, [^)]*\) \{\n", re.M)
_READ = re.compile(r"=arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0;")


class LayoutError(ValueError):
    """The generated file is not laid out as this module expects (a CasADi version that writes its
    function bodies otherwise)."""


def plain_input_reads(source: str) -> str:
    """``source`` (one CasADi CodeGenerator file) with each function's input reads made plain."""
    heads = list(_BODY.finditer(source))
    if len(heads) != source.count("\nstatic int casadi_f"):
        raise LayoutError("a function body's signature is not CasADi's (const casadi_real** arg, ...)")
    out, pos = [], 0
    for head, nxt in zip(heads, [*heads[1:], None]):
        end = nxt.start() if nxt else len(source)
        body = source[head.end(): end]
        reads = _READ.findall(body)
        if reads:
            size = max(int(k) for _, k in reads) + 1
            inputs = sorted({int(i) for i, _ in reads})
            top = [f"  static const casadi_real rrarm_zeros[{size}] = {{0}};\n",
                   *(f"  const casadi_real* rrarm_in{i} = arg[{i}] ? arg[{i}] : rrarm_zeros;\n" for i in inputs)]
            body = "".join(top) + _READ.sub(lambda m: f"=rrarm_in{m.group(1)}[{m.group(2)}];", body)
        out += [source[pos: head.end()], body]
        pos = end
    out.append(source[pos:])
    return "".join(out)
