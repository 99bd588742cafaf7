"""Per-joint plant models for PID tuning (rrarm.stability.tuning, docs/tuning.md).

Every model is one second-order transfer function per joint,

    G_i(s) = 1 / (m_i s^2 + d_i s + k_i),

either the paper's linear plant (eq. 25: G_p = b / (s^2 + a1 s + a0), so m = 1/b, d = a1/b,
k = a0/b) or a robot linearised at a rest point q0 (qd0 = 0, tau0 = G(q0)):

    H(q0) dqdd + D dqd + K_G dq = dtau,   K_G = dG/dq (q0)                        (from eq. 5)

(C(q, qd) qd is quadratic in qd, so its derivatives vanish at qd = 0.)  The coupled model is the
state space A = [[0, I], [-H^-1 K_G, -H^-1 D]], B = [[0], [H^-1]] with state (dq, dqd).

Per joint the tuner uses the diagonal choice G_i = 1 / (H_ii s^2 + d_i s + K_G,ii): the plant that
joint i sees when every other joint is held at its set point (dq_j = 0), which is what the other
joints' PID loops do at and below their bandwidth when all loops are tuned alike.  The other
natural choice, [(H s^2 + D s + K_G)^-1]_ii (the other joints free, torque zero), ignores that
they are controlled.  The coupling H_ij is left out of the design; `ArmLinearisation.ss()` keeps
it, and the tuner checks the coupled closed loop with it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

__all__ = ["ArmLinearisation", "JointPlant", "linear_plant_joints", "linearise_arm"]


@dataclass(frozen=True)
class JointPlant:
    """G(s) = 1 / (m s^2 + d s + k): m > 0 (inertia), d friction, k stiffness (k < 0: unstable)."""

    m: float
    d: float
    k: float

    def tf(self) -> control.TransferFunction:
        return control.tf([1.0], [self.m, self.d, self.k])

    def response(self, w) -> np.ndarray:
        """G(j w) for the frequencies w [rad/s] (numpy, complex)."""
        s = 1j * np.asarray(w, dtype=float)
        return 1.0 / (self.m * s**2 + self.d * s + self.k)

    def text(self) -> str:
        """'1/(7.139 s^2 - 26.14)': the terms that are not zero, with their signs."""
        terms = [f"{self.m:.4g} s^2"]
        for c, power in ((self.d, " s"), (self.k, "")):
            if c:
                terms.append(f"{'-' if c < 0 else '+'} {abs(c):.4g}{power}")
        return f"1/({' '.join(terms)})"

    @property
    def unstable_poles(self) -> np.ndarray:
        """Poles with a positive real part (k < 0: one, at s = sqrt(-k/m) when d = 0)."""
        poles = np.roots([self.m, self.d, self.k])
        return poles[poles.real > 0]


def linear_plant_joints(n: int = 2, a1: float = 3.0, a0: float = 25.0, b: float = 1.0) -> tuple[JointPlant, ...]:
    """n copies of eq. 25, G_p = b / (s^2 + a1 s + a0) (the scenario's plant `type: linear`)."""
    if not b or not math.isfinite(b):
        raise ValueError(f"b must be a finite non-zero number, got {b}")
    return (JointPlant(1.0 / b, a1 / b, a0 / b),) * n


@dataclass(frozen=True)
class ArmLinearisation:
    """A robot linearised at the rest point q0: H (n, n), D (n, n), K_G = dG/dq (n, n), tau0 = G(q0)."""

    robot: str
    q0: np.ndarray
    H: np.ndarray
    D: np.ndarray
    K_G: np.ndarray
    tau0: np.ndarray

    @property
    def n(self) -> int:
        return len(self.q0)

    @property
    def A(self) -> np.ndarray:
        """(2n, 2n): d/dt (dq, dqd) = A (dq, dqd) + B dtau."""
        n = self.n
        Hinv = np.linalg.inv(self.H)
        return np.block([[np.zeros((n, n)), np.eye(n)], [-Hinv @ self.K_G, -Hinv @ self.D]])

    @property
    def B(self) -> np.ndarray:
        """(2n, n)."""
        return np.vstack([np.zeros((self.n, self.n)), np.linalg.inv(self.H)])

    def ss(self) -> control.StateSpace:
        """The coupled model dtau -> dq, n inputs, n outputs, 2n states."""
        n = self.n
        C = np.hstack([np.eye(n), np.zeros((n, n))])
        return control.ss(self.A, self.B, C, np.zeros((n, n)))

    def joints(self) -> tuple[JointPlant, ...]:
        """The diagonal per-joint models 1 / (H_ii s^2 + d_i s + K_G,ii) (see the module docstring)."""
        return tuple(JointPlant(float(self.H[i, i]), float(self.D[i, i]), float(self.K_G[i, i]))
                     for i in range(self.n))


def linearise_arm(robot, q0, step: float = 1e-5) -> ArmLinearisation:
    """The robot (an rrarm.model.robot.Robot) linearised at the rest point q0 (n,).

    K_G by central differences of the generated G over one batch call of 2n states,
    K_G[:, j] = (G(q0 + h e_j) - G(q0 - h e_j)) / (2 h), h = step * max(1, |q0_j|)
    (truncation ~h^2, rounding ~eps/h: both about 1e-10 relative at the default step).
    """
    q0 = np.asarray(q0, dtype=float)
    n = robot.n
    if q0.shape != (n,):
        raise ValueError(f"q0 must have {n} entries for robot {robot.name}, got {q0.size}")
    if not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 must be finite, got {q0.tolist()}")
    h = step * np.maximum(1.0, np.abs(q0))
    Q = np.concatenate([q0 + np.diag(h), q0 - np.diag(h)])        # (2n, n): + steps, then - steps
    G = robot.G_batch(np.ascontiguousarray(Q))
    K_G = ((G[:n] - G[n:]) / (2.0 * h)[:, None]).T                # column j: dG/dq_j
    return ArmLinearisation(robot=robot.name, q0=q0, H=np.asarray(robot.H(q0), dtype=float),
                            D=np.asarray(robot.D, dtype=float), K_G=K_G,
                            tau0=np.asarray(robot.G(q0), dtype=float))
