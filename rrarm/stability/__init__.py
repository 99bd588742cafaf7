"""Stability checks of the linear blocks of the adaptive loops (paper section VII).

``positive_real(sys)`` tests a square Z(s) = D + C (sI - A)^-1 B (paper eq. 26) for positive
realness (hyperstability of the feedback block) and strict positive realness (what an adaptive
law of the form theta_dot = -Gamma phi eps needs for asymptotic convergence of eps).
"""

from rrarm.stability.positive_real import PositiveRealResult, as_abcd, positive_real

__all__ = ["PositiveRealResult", "as_abcd", "positive_real"]
