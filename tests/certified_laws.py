"""The controllers' certified laws as the tests read them: from the registry.  Each controller's
entry names its law in plain NumPy (`ControllerEntry.certified_law`, written beside the controller
from the pieces of rrarm.control.certified), so a new controller brings its own; this module gives
them by kind and by built law, and keeps the constants typed from the paper that the tests compare
the defaults with.

    KINDS[type](controller, t, q, qd, xc, sig) -> (tau, xc_dot)      the registered kinds' laws
    law_of(part)                                                     the law of a built law object
    certified(c, t, q, qd, xc, sig)                                  (tau, xc_dot) as flat arrays
"""
from __future__ import annotations

import numpy as np

from rrarm.control.certified import law_of  # noqa: F401  (the law of a built law, by its class)
from rrarm.control.registry import controllers

# Table II of the paper: error -> (K_p, K_I, K_D, N) of eq. 27, typed from the paper.
TABLE_II_PAPER = {"q1": (-37.81, -78.28, -4.541, 974.0), "q2": (-32.93, -67.78, -3.955, 921.0),
                  "qd1": (-2.00, -315.0, 0.0, 100.0), "qd2": (-1.882, -98.42, 0.0, 100.0)}
# eq. 24: W_m = 1 / (s^2 + 8 s + 25) as (a_m1, a_m0, b_m) of b_m / (s^2 + a_m1 s + a_m0).
EQ24 = (8.0, 25.0, 1.0)


class _Kinds(dict):
    """{type: certified law} of every registered controller, read when asked (a kind registered
    later is there too)."""

    def __missing__(self, name):
        return controllers()[name].certified_law

    def __contains__(self, name) -> bool:
        return name in controllers()

    def get(self, name, default=None):
        return self[name] if name in self else default

    def keys(self):
        return controllers().keys()


KINDS = _Kinds()


def certified(c, t, q, qd, xc, sig):
    """(tau, xc_dot) of the certified law of the built controller c, flat arrays."""
    tau, xc_dot = law_of(c)(c, t, np.asarray(q, float), np.asarray(qd, float), np.asarray(xc, float), sig)
    return np.asarray(tau, float).ravel(), np.asarray(xc_dot, float).ravel()


def __getattr__(name: str):
    """The pieces and laws under the names this module gave them before they moved beside the
    controllers: the pieces of rrarm.control.certified, and the laws by their old function names."""
    import rrarm.control as control
    from rrarm.control import certified as pieces
    laws = {"pd": control.PD, "computed_torque": control.ComputedTorque, "slotine_li": control.SlotineLi,
            "linear_mrac": control.LinearMRAC, "pid": control.PID, "parallel": control.Sum,
            "model_reference": control.ModelReference, "operational_space": control.OperationalSpace,
            "force": control.ForceControl}
    if name in laws:
        return laws[name].certified_law
    if name == "_quaternion":
        return pieces.quaternion
    if hasattr(pieces, name):
        return getattr(pieces, name)
    raise AttributeError(f"module 'certified_laws' has no attribute {name!r}")
