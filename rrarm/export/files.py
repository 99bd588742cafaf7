"""The files of an exported controller (rrarm/export/templates/), from an ExportPlan: the header
with its tables, the API source, the generated arithmetic, the example, a Makefile, a
CMakeLists.txt, a ctypes wrapper and a README.

    files = render(plan, prefix="rrarm_ctrl", title=..., scenario="scenarios/adaptive.yaml")
    {name: text}
"""
from __future__ import annotations

import re
from importlib import resources
from string import Template

import casadi as ca
import numpy as np

from rrarm.export.c_code import generated_math

PREFIX_RULE = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,40}$")
EXAMPLE_STEPS = 5


def _template(name: str) -> Template:
    return Template(resources.files("rrarm.export").joinpath("templates", name).read_text())


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_double(v: float) -> str:
    """A C literal that reads back as exactly v."""
    return repr(float(v)) if "e" in repr(float(v)) or "." in repr(float(v)) else repr(float(v)) + ".0"


def _names(what: str, names: list) -> dict:
    """{what}_list: the names as C string literals, {what}_width: the longest plus its NUL."""
    return {f"{what}_list": _rows([_c_string(name) for name in names], 2) or '  ""',
            f"{what}_width": max((len(name.encode()) for name in names), default=0) + 1}


def _rows(values: list, per_line: int = 4) -> str:
    lines = [", ".join(values[i:i + per_line]) for i in range(0, len(values), per_line)]
    return ",\n".join("  " + line for line in lines) if lines else ""


def render(plan, prefix: str, title: str, scenario: str, version: str) -> dict:
    """{file name: text} of the export of `plan` with C names prefixed by `prefix`."""
    if not PREFIX_RULE.match(prefix):
        raise ValueError(f"--prefix: {prefix!r} is not a C identifier of up to 41 letters, digits and '_'")
    math, sizes = generated_math({"step": plan.step, "init": plan.init}, prefix)
    sz = tuple(max(max(s[k] for s in sizes.values()), 1) for k in range(4))
    n, nx, nw = plan.n, plan.n_states, len(plan.params)
    inputs = [*plan.signals, *((("measured", sum(s for _, s in plan.measured)),) if plan.measured else ())]
    P = prefix.upper()
    period, rate = plan.period, 1.0 / plan.period
    memory_doubles = 1 + max(nw, 1) + 2 * max(nx, 1) + n + sz[3] + sz[2]
    measured_names = ", ".join(name for name, _ in plan.measured)
    signal_names = ", ".join(name for name, _ in plan.signals)
    step_doc = ""
    if plan.signals:
        step_doc += f", the reference's {signal_names} ({', '.join(f'{P}_N_{s.upper()}' for s, _ in plan.signals)})"
    if plan.measured:
        step_doc += f", and the measured {measured_names} stacked in `measured` ({P}_N_MEASURED)"
    size_macros = "".join(f"#define {P}_N_{name.upper()} {size}\n" for name, size in inputs)
    q0, qd0 = plan.plant.outputs(plan.plant.initial_state())
    fields = {
        "title": title, "version": version, "scenario": scenario, "controller": type(plan.controller).__name__,
        "prefix": prefix, "PREFIX": P, "guard": f"{P}_RRARM_CTRL_H", "math_guard": f"{P}_MATH_H",
        "n": n, "n_states": nx, "n_params": nw, "n_states_or_1": max(nx, 1), "n_params_or_1": max(nw, 1),
        "period_c": _c_double(period), "period_py": repr(float(period)), "period_text": f"{period:.6g}",
        "rate_text": f"{rate:.6g}", "memory_doubles": memory_doubles, "size_macros": size_macros,
        "sz_arg": sz[0], "sz_res": sz[1], "sz_iw": sz[2], "sz_w": sz[3], "casadi_version": ca.__version__,
        "saturation_text": "the torque limits tau_max of the parameters applied to " if plan.sampling.saturation
        else "", "signal_text": "".join(f", {s}" for s, _ in plan.signals),
        "reference_text": ("The reference generator of the scenario is part of the library: step reads the time t."
                           if plan.with_reference else f"Exported without the reference generator (--no-reference): "
                           f"step takes {signal_names} at t."),
        "input_names": "".join(f", {name}" for name, _ in inputs),
        "step_doc": step_doc, "step_args": "".join(f"const double *{name}, " for name, _ in inputs),
        "step_inputs": "".join(f", {name}" for name, _ in inputs),
        "null_checks": "".join(f" || !{name}" for name, _ in inputs),
        "finite_checks": "".join(f" || !all_finite({name}, {size})" for name, size in inputs),
        "extra_arg_lines": "".join(f"  arg[{5 + i}] = {name};\n" for i, (name, _) in enumerate(inputs)),
        "defaults": _rows([_c_double(v) for v in plan.params]) or "  0.0",
        **_names("param", plan.param_names), **_names("state", plan.state_names),
        "param_table": "\n".join(f" * {i:4d}  {name} = {v:.17g}" for i, (name, v) in
                                 enumerate(zip(plan.param_names, plan.params))) or " * (none)",
        "state_table": "\n".join(f" * {i:4d}  {name}" for i, name in enumerate(plan.state_names)) or " * (none)",
        "steps": EXAMPLE_STEPS, "q0": ", ".join(_c_double(v) for v in np.asarray(q0, float).ravel()),
        "qd0": ", ".join(_c_double(v) for v in np.asarray(qd0, float).ravel()),
        "signal_decls": "".join(f"  double {name}[{size}] = {{0}};\n" for name, size in inputs),
        "signal_args": "".join(f"{name}, " for name, _ in inputs), "step_call_args": "".join(f"{name}, " for name, _ in inputs),
        "inputs_py": repr(tuple(inputs)), "py_step_doc": "".join(f", {name}" for name, _ in inputs),
    }
    out = {
        "rrarm_ctrl.h": _template("rrarm_ctrl.h.in").substitute(fields),
        "rrarm_ctrl.c": _template("rrarm_ctrl.c.in").substitute(fields),
        f"{prefix}_math.h": _template("math.h.in").substitute(fields),
        f"{prefix}_math.c": (f"/* The generated arithmetic of the exported controller (CasADi {ca.__version__}); "
                             f"called by rrarm_ctrl.c.\n * Generated by rrarm-export (rrarm {version}) from "
                             f"{scenario}. */\n#include <math.h>\n\n#include \"{prefix}_math.h\"\n\n" + math),
        "example.c": _template("example.c.in").substitute(fields),
        "Makefile": _template("Makefile.in").substitute(fields),
        "CMakeLists.txt": _template("CMakeLists.txt.in").substitute(fields),
        "rrarm_ctrl.py": _template("rrarm_ctrl.py.in").substitute(fields),
        "README.md": _template("README.md.in").substitute(fields),
    }
    return out
