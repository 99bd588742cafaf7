"""Words and units for the figures of a sweep: what a metric path (rrarm.sweep.metric_names) or an
input column (a dotted path into the scenario, rrarm.scenario.paths) measures, for a reader:
``joints[0].iae`` is "IAE of e1" in rad s, ``segments[1].max_abs_e_settled`` "max |e| after
settling, from event 1 on" in rad, ``controller.K_D`` "K_D" in N m s/rad.  The units of joint
quantities follow the robot's joint types (rrarm.analysis.run_robot.UNITS: rad or m, N m or N)."""
from __future__ import annotations

from rrarm.analysis.run_robot import UNITS
from rrarm.scenario import paths

_JOINT = {"iae": ("IAE of e{j}", "{q} s"), "ise": ("ISE of e{j}", "{q}^2 s"), "rms_e": ("RMS of e{j}", "{q}"),
          "max_abs_e": ("max |e{j}|", "{q}"), "max_abs_e_settled": ("max |e{j}| after settling", "{q}"),
          "rms_edot": ("RMS of edot{j}", "{qd}"), "max_abs_tau": ("max |tau{j}|", "{tau}"),
          "rms_tau": ("RMS of tau{j}", "{tau}")}
_PARAMS = {"relative_error": ("relative error", "-"), "relative_error_initial": ("relative error at the start", "-"),
           "error_norm": ("error norm", "mixed units")}
_STEP = {"overshoot_pct": ("overshoot", "%"), "settling_time": ("settling time", "s"),
         "peak_abs_e": ("peak |e|", "{q}"), "final": ("final value", "{q}"), "step": ("step", "{q}")}
_TASK = {"max_abs_x_e_settled": ("max |x - x_d| after settling", "m"),
         "max_norm_x_e_settled": ("max ||x - x_d|| after settling", "m")}
_FORCE = {"max_abs_force_error": ("max |f_e - f_d|", "N"), "max_abs_force_error_settled": ("max |f_e - f_d| after settling", "N"),
          "rms_force_error": ("RMS of f_e - f_d", "N")}
_INPUTS = {"K_D": "N m s/rad", "K_P": "N m/rad", "lam": "1/s", "Gamma": "theta^2/(N m)", "mass": "kg", "time": "s"}


def _joint_units(joint_types, j: int | None) -> dict:
    """{q, qd, tau} of joint j, or of all joints ("rad or m" when they differ)."""
    kinds = [joint_types[j]] if j is not None and j < len(joint_types) else list(joint_types) or ["revolute"]
    return {key: " or ".join(dict.fromkeys(UNITS.get(k, UNITS["revolute"])[key] for k in kinds))
            for key in ("q", "qd", "tau")}


def describe_metric(name: str, joint_types=()) -> tuple[str, str]:
    """(words, unit) of a metric path; the path itself and '-' for one this table does not know."""
    parts = paths.parse(name)
    return _describe(parts, tuple(joint_types)) or (name, "-")


def _describe(parts: tuple, joint_types: tuple):
    head, rest = parts[0], parts[1:]
    every = _joint_units(joint_types, None)
    if head == "max_abs_e_settled" and not rest:
        return "max |e| after settling", every["q"]
    if head == "samples":
        return "stored samples", "-"
    if head == "settle_window":
        return "settling window", "s"
    if head == "joints" and len(rest) == 2 and rest[1] in _JOINT:
        words, unit = _JOINT[rest[1]]
        return words.format(j=rest[0] + 1), unit.format(**_joint_units(joint_types, rest[0]))
    if head in ("theta", "base_parameters") and len(rest) == 1 and rest[0] in _PARAMS:
        words, unit = _PARAMS[rest[0]]
        return f"{'base-parameter' if head == 'base_parameters' else 'theta'} {words}", unit
    if head == "steps" and len(rest) == 2 and rest[1] in _STEP:
        words, unit = _STEP[rest[1]]
        return f"{words} of step {rest[0] + 1}", unit.format(**every)
    if head == "task_space" and rest and rest[0] in _TASK:
        return _TASK[rest[0]]
    if head == "force" and rest and rest[0] in _FORCE:
        return _FORCE[rest[0]]
    if head == "segments" and len(rest) >= 2:
        k, inner = rest[0], rest[1:]
        where = "from the start" if k == 0 else f"from event {k} on"
        if inner[0] in ("parameters_start", "parameters_end") and len(inner) > 1:
            found = _describe(inner[1:], joint_types)
            when = "at the start" if inner[0] == "parameters_start" else "at the end"
            return None if found is None else (f"{found[0]}, {when} of the segment {where}", found[1])
        found = _describe(inner, joint_types)
        return None if found is None else (f"{found[0]}, {where}", found[1])
    return None


def describe_input(column: str, joint_types=()) -> tuple[str, str]:
    """(words, unit) of a sweep's input column: its last key (K_D, mass, m1, q0[1]) and its unit."""
    from rrarm.analysis.units import parameter_dimension, unit_text
    parts = paths.parse(column)
    keys = [p for p in parts if isinstance(p, str)]
    index = parts[-1] if isinstance(parts[-1], int) else None
    key = keys[-1]
    words = key if index is None else f"{key}[{index}]"
    if keys[0] == "events" and key == "mass":
        return "payload mass", "kg"
    if key in _INPUTS:
        return words, _INPUTS[key]
    if key in ("q0", "qd0"):
        units = _joint_units(joint_types, index)
        return words, units["q" if key == "q0" else "qd"]
    if len(keys) >= 2 and keys[-2] == "params":
        try:
            return words, unit_text(parameter_dimension(key, joint_types))
        except ValueError:
            pass
    return words, "as in the scenario file"
