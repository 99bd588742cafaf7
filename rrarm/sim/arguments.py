"""What simulate(), simulate_batch() and ClosedLoop check of the arguments a user passes, before
any graph is built: a ValueError naming the argument instead of a CasADi assertion from deep
inside the loop's construction (a zero chunk size, a controller for another robot, a reference
with one entry per joint of another robot, an event's parameter vector of the wrong length or
not physical)."""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

_PLANT = ("n", "n_states", "initial_state", "parameter_vector", "outputs", "dynamics")
_CONTROLLER = ("n_states", "initial_state", "law", "desired")


def count(name: str, value, minimum: int = 1) -> int:
    """An integer >= minimum (not a bool, not a float)."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def positive(name: str, value) -> float:
    """A finite number > 0."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or not value > 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def text(name: str, value) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{name} must be a string, got {type(value).__name__}")
    return value


def torque_limits(tau_max, n: int) -> tuple | None:
    """tau_max as one positive finite limit per joint (a scalar applies to all), or None."""
    if tau_max is None:
        return None
    try:
        a = np.atleast_1d(np.asarray(tau_max, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"tau_max must be a number or {n} numbers (one per joint), got {tau_max!r}") from None
    if a.ndim != 1 or a.shape not in ((1,), (n,)):
        raise ValueError(f"tau_max must be a number or {n} numbers (one per joint), got shape {a.shape}")
    if not np.all(np.isfinite(a)) or not np.all(a > 0):
        raise ValueError(f"tau_max must be positive and finite, got {a.tolist()}")
    return tuple(float(v) for v in np.broadcast_to(a, (n,)))


def _of(obj) -> str:
    name = getattr(getattr(obj, "robot", None), "name", None)
    return f" (robot {name})" if isinstance(name, str) else ""


def check_parts(plant, controller, reference) -> None:
    """The plant, controller and reference fit together: the attributes the loop reads exist,
    the controller is for as many joints as the plant has, a joint-space reference has one entry
    per joint, initial states have the declared sizes and are finite."""
    for name, obj, needed in (("plant", plant, _PLANT), ("controller", controller, _CONTROLLER)):
        missing = [a for a in needed if not hasattr(obj, a)]
        if missing:
            raise ValueError(f"{name}: a {type(obj).__name__} is not a {name} (no {', '.join(missing)})")
    if not hasattr(reference, "signals"):
        raise ValueError(f"reference: a {type(reference).__name__} is not a reference (no signals)")
    n = plant.n
    for name, obj in (("controller", controller), ("reference", reference)):
        m = getattr(obj, "n", None)
        if isinstance(m, Integral) and m != n:
            raise ValueError(f"{name}: it is for {m} joints{_of(obj)}, the plant has {n}{_of(plant)}")
    for name, obj, size in (("plant", plant, plant.n_states), ("controller", controller, controller.n_states)):
        x0 = np.asarray(obj.initial_state(), dtype=float).ravel()
        if x0.shape != (size,):
            raise ValueError(f"{name}: initial_state() has {x0.size} entries, n_states is {size}")
        if not np.all(np.isfinite(x0)):
            raise ValueError(f"{name}: initial_state() is not finite")
    if not np.all(np.isfinite(np.asarray(plant.parameter_vector(), dtype=float))):
        raise ValueError("plant: its parameter vector is not finite")


def check_events(events, plant, name: str = "events") -> tuple:
    """Events as a tuple of ParameterEvent-like objects (time, p) whose p fits the plant: its
    length, finite, and -- for an arm -- physical (rrarm.model.physical)."""
    if not isinstance(events, (tuple, list)):
        raise ValueError(f"{name} must be a tuple of ParameterEvent, got {type(events).__name__}")
    n_p = len(plant.parameter_vector())
    robot = getattr(plant, "robot", None)
    for k, ev in enumerate(events):
        if not (hasattr(ev, "time") and hasattr(ev, "p")):
            raise ValueError(f"{name}[{k}] must be a ParameterEvent (time, p), got {type(ev).__name__}")
        where = f"{name}[{k}].p"
        if robot is not None and hasattr(robot, "manifest"):
            from rrarm.model.physical import check_vector
            check_vector(robot.manifest, ev.p, where)
            continue
        p = np.asarray(ev.p, dtype=float).ravel()
        if p.shape != (n_p,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{where} must be {n_p} finite numbers (the plant's parameters), got {p.size}")
    return tuple(events)
