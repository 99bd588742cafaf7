"""The identification model's columns and their stacked, compressed form.

    tau(t_k) = W(q_k, qd_k, qdd_k) x,   W = [ Y_b(q, qd, qd, qdd) | F(qd, qdd) ]        (k = 1..N)

Y_b the robot's base regressor (its manifest's theta_b, rrarm.model.Robot.Y_b with qr = q), F the
joint terms: one block per kind of term, each n columns with joint i's column nonzero in row i
only (a diagonal block), so each term of each joint is one parameter.  The blocks, in order:

    viscous   d_i    qd_i         (the model's D, Robot.Y_friction; implemented)
    coulomb   fc_i   sign(qd_i)   (slot: added with the model's Coulomb friction)
    offset    o_i    1            (slot)
    armature  Ia_i   qdd_i        (slot)

A new term is one FrictionTerm in JOINT_TERMS; nothing else names the terms.

The N n x p stacked regressor is never formed: each chunk of samples is folded into one
triangular factor per joint, R_j of the QR factorisation of [W_j | tau_j] (W_j the rows of joint
j; "TSQR": QR of [R_j; chunk] replaces R_j), so 10^5 samples of 7 joints take (p + 1)^2 numbers
per joint and every least-squares quantity follows exactly: ||W_j x - tau_j||^2 = ||R_j [x; -1]||^2.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from rrarm.identify.data import Measurements
from rrarm.model.base_parameters import base_names

CHUNK = 8192                     # samples per chunk: (CHUNK, n, p) doubles at a time


@dataclass(frozen=True)
class FrictionTerm:
    kind: str
    symbol: str                                  # parameter names symbol1..symboln
    column: Callable                             # (qd, qdd) -> (N, n), joint i's column in row i


JOINT_TERMS = (
    FrictionTerm("viscous", "d", lambda qd, qdd: qd),
)


def _readable(expr: str, theta_names) -> str:
    """A manifest combination ('theta2 + L1*theta4') with theta_k replaced by its name ('mx1 + L1*m2')."""
    import re
    return re.sub(r"\btheta(\d+)\b", lambda m: theta_names[int(m.group(1)) - 1], expr)


@dataclass(frozen=True)
class Layout:
    """The parameters x = [theta_b; joint terms] of a robot and their names."""

    robot: object
    terms: tuple = JOINT_TERMS

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def n_base(self) -> int:
        return len(self.robot.manifest["theta_b"])

    @property
    def size(self) -> int:
        return self.n_base + len(self.terms) * self.n

    @property
    def names(self) -> list[str]:
        """b1..b_nb, then each term's symbol per joint (d1..dn)."""
        return [f"b{k + 1}" for k in range(self.n_base)] + self.term_names

    @property
    def term_names(self) -> list[str]:
        return [f"{t.symbol}{i + 1}" for t in self.terms for i in range(self.n)]

    @property
    def combinations(self) -> list[str]:
        """What each parameter is: the base combination in theta's names, or the joint term."""
        names = self.robot.theta_names
        return ([_readable(e, names) for e in base_names(self.robot.folder)]
                + [f"{t.kind} friction of joint {i + 1}" if t.kind in ("viscous", "coulomb") else
                   f"{t.kind} of joint {i + 1}" for t in self.terms for i in range(self.n)])

    def true_values(self, robot) -> np.ndarray:
        """x of a robot whose parameters are known (robot.theta_b and its d)."""
        d = np.array([robot.parameters[f"d{i + 1}"] for i in range(self.n)])
        return np.concatenate([robot.theta_b, d])

    def rows(self, q, qd, qdd) -> np.ndarray:
        """W : (N, n, p) for N states."""
        Yb = self.robot.Y_b_batch(q, qd, qd, qdd)
        blocks = [Yb]
        for term in self.terms:
            col = term.column(qd, qdd)
            blocks.append(col[:, :, None] * np.eye(self.n)[None, :, :])
        return np.concatenate(blocks, axis=2)

    def predict(self, x: np.ndarray, meas: Measurements) -> np.ndarray:
        """tau : (N, n) = W x at every sample, in chunks."""
        out = np.empty_like(meas.q)
        for s in range(0, len(meas), CHUNK):
            cut = slice(s, s + CHUNK)
            out[cut] = self.rows(meas.q[cut], meas.qd[cut], meas.qdd[cut]) @ x
        return out


@dataclass
class Compressed:
    """R[j] : (p + 1, p + 1) upper triangular with R[j]^T R[j] = [W_j tau_j]^T [W_j tau_j]; N samples."""

    R: np.ndarray                 # (n, p + 1, p + 1)
    samples: int

    def residual_norms(self, x: np.ndarray) -> np.ndarray:
        """||W_j x - tau_j|| per joint."""
        v = np.append(x, -1.0)
        return np.linalg.norm(self.R @ v, axis=1)


def compress(layout: Layout, meas: Measurements) -> Compressed:
    n, p = layout.n, layout.size
    R = np.zeros((n, p + 1, p + 1))
    for s in range(0, len(meas), CHUNK):
        cut = slice(s, s + CHUNK)
        W = layout.rows(meas.q[cut], meas.qd[cut], meas.qdd[cut])
        for j in range(n):
            block = np.column_stack([W[:, j, :], meas.tau[cut, j]])
            R[j] = _upper(np.vstack([R[j], block]), p + 1)
    return Compressed(R, len(meas))


def _upper(A: np.ndarray, k: int) -> np.ndarray:
    """The k x k triangular factor of A (k columns, any number of rows), zero-padded when A has
    fewer rows than columns."""
    r = np.linalg.qr(A, mode="r")
    if r.shape[0] < k:
        r = np.vstack([r, np.zeros((k - r.shape[0], k))])
    return r
