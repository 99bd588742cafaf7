"""Stability checks of the linear blocks of the adaptive loops (paper section VII).

``positive_real(sys)`` tests a square Z(s) = D + C (sI - A)^-1 B (paper eq. 26) for positive
realness (hyperstability of the feedback block) and strict positive realness (what an adaptive
law of the form theta_dot = -Gamma phi eps needs for asymptotic convergence of eps).

The names load on first use (PEP 562): the positive-real test needs python-control (over a second
to import), which rrarm-sim's certificate check of a joint-space scenario never touches.
"""
from importlib import import_module

__all__ = ["PositiveRealResult", "as_abcd", "positive_real"]


def __getattr__(name: str):
    if name in __all__:
        value = getattr(import_module("rrarm.stability.positive_real"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'rrarm.stability' has no attribute {name!r}")
