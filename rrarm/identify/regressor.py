"""The identification model's columns and their stacked, compressed form.

    tau(t_k) = W(q_k, qd_k, qdd_k) x,   W = [ Y_b(q, qd, qd, qdd) | F(qd, qdd) ]        (k = 1..N)

Y_b the robot's base regressor (its manifest's theta_b, rrarm.model.Robot.Y_b with qr = q), F the
joint terms: one block per kind of term, each n columns with joint i's column nonzero in row i
only (a diagonal block), so each term of each joint is one parameter.  The blocks, in order:

    viscous   d_i        qd_i         (the model's D, every robot)
    coulomb   Fc_i       sign(qd_i)   (robots that declare Coulomb friction)
    offset    offset_i   1            (robots that declare offsets)

A robot's blocks are the manifest's joint_terms.friction_blocks (docs/robots.md, "Joint terms"):
the kinds its description declares, in the order of its theta_friction.  Identification fits the
exact dry friction Fc_i sign(qd_i), where the model, its plant and its adaptive laws use the smooth
Fc_i tanh(qd_i / eps): the two agree for |qd_i| >> eps, and a sample near qd_i = 0 (a reversal)
is where they differ.  A declared armature is no joint term here: the reflected Ia_i = Im_i gear_i^2
is part of H, so of theta and of Y_b (its column qdd_i e_i merges with the link inertias about the
same axis: for a first joint about a fixed axis only Izz1 + Ia1 is identifiable).

A new term is one FrictionTerm in JOINT_TERMS; nothing else names the terms.

The N n x p stacked regressor is never formed: each chunk of samples is added into one Gram
matrix per joint, G_j = A_j^T A_j of A_j = [W_j | tau_j] S^-1 (W_j the rows of joint j, S the
columns' RMS over the first chunk: the Gram matrix of equilibrated columns, whose condition is the
square of the scaled regressor's -- a few hundred for an excitation trajectory, not the 1e4-1e8 of
the raw columns), and R_j = Lambda^1/2 V^T S of its eigendecomposition G_j = V Lambda V^T, so
||W_j x - tau_j||^2 = ||R_j [x; -1]||^2 and 10^5 samples of 7 joints take (p + 1)^2 numbers per
joint.  A QR factor per chunk ("TSQR") would not square the condition, and costs 20x the
Gram's dsyrk: 5 s for 10^5 samples of the panda on one core against 0.25 s.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from rrarm.identify.data import Measurements
from rrarm.model.base_parameters import base_names

CHUNK = 2048                     # samples per chunk: (n, CHUNK, p + 1) doubles at a time (in cache)


@dataclass(frozen=True)
class FrictionTerm:
    kind: str
    symbol: str                                  # parameter names symbol1..symboln
    column: Callable                             # (qd, qdd) -> (N, n), joint i's column in row i
    nonnegative: bool = True                     # the consistent estimate keeps it >= 0


JOINT_TERMS = (
    FrictionTerm("viscous", "d", lambda qd, qdd: qd),
    FrictionTerm("coulomb", "Fc", lambda qd, qdd: np.sign(qd)),
    FrictionTerm("offset", "offset", lambda qd, qdd: np.ones_like(qd), nonnegative=False),
)


def robot_terms(robot) -> tuple:
    """The JOINT_TERMS of a robot: viscous, and the kinds its description declares."""
    blocks = robot.manifest.get("joint_terms", {}).get("friction_blocks", ["viscous"])
    return tuple(t for t in JOINT_TERMS if t.kind in blocks)


def _readable(expr: str, theta_names) -> str:
    """A manifest combination ('theta2 + L1*theta4') with theta_k replaced by its name ('mx1 + L1*m2')."""
    import re
    return re.sub(r"\btheta(\d+)\b", lambda m: theta_names[int(m.group(1)) - 1], expr)


@dataclass(frozen=True)
class Layout:
    """The parameters x = [theta_b; joint terms] of a robot and their names."""

    robot: object
    terms: tuple | None = None         # default: the robot's (robot_terms)

    def __post_init__(self):
        if self.terms is None:
            object.__setattr__(self, "terms", robot_terms(self.robot))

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
        """x of a robot whose parameters are known (robot.theta_b and its joint terms d, Fc, offset)."""
        terms = np.array([robot.parameters[name] for name in self.term_names])
        return np.concatenate([robot.theta_b, terms])

    def rows(self, q, qd, qdd) -> np.ndarray:
        """W : (N, n, p) for N states."""
        Yb = self.robot.Y_b_batch(q, qd, qd, qdd)
        blocks = [Yb]
        for term in self.terms:
            col = term.column(qd, qdd)
            blocks.append(col[:, :, None] * np.eye(self.n)[None, :, :])
        return np.concatenate(blocks, axis=2)

    def augmented(self, q, qd, qdd, tau) -> np.ndarray:
        """[W_j | tau_j] of every joint j, (n, N, p + 1), each joint's rows contiguous."""
        N, n, nb = q.shape[0], self.n, self.n_base
        A = np.zeros((n, N, self.size + 1))
        A[:, :, :nb] = self.robot.Y_b_batch(q, qd, qd, qdd).transpose(1, 0, 2)
        for k, term in enumerate(self.terms):
            col = term.column(qd, qdd)
            for j in range(n):
                A[j, :, nb + k * n + j] = col[:, j]
        A[:, :, -1] = tau.T
        return A

    def predict(self, x: np.ndarray, meas: Measurements) -> np.ndarray:
        """tau : (N, n) = W x at every sample, in chunks."""
        out = np.empty_like(meas.q)
        for s in range(0, len(meas), CHUNK):
            cut = slice(s, s + CHUNK)
            out[cut] = self.rows(meas.q[cut], meas.qd[cut], meas.qdd[cut]) @ x
        return out


@dataclass
class Compressed:
    """R[j] : (p + 1, p + 1) with R[j]^T R[j] = [W_j tau_j]^T [W_j tau_j]; N samples."""

    R: np.ndarray                 # (n, p + 1, p + 1)
    samples: int

    def residual_norms(self, x: np.ndarray) -> np.ndarray:
        """||W_j x - tau_j|| per joint."""
        v = np.append(x, -1.0)
        return np.linalg.norm(self.R @ v, axis=1)


def compress(layout: Layout, meas: Measurements) -> Compressed:
    from threadpoolctl import threadpool_limits
    n, p = layout.n, layout.size
    G = np.zeros((n, p + 1, p + 1))
    scale = None
    # one BLAS thread: these products are small, and a threaded BLAS on busy cores is many times slower
    with threadpool_limits(limits=1, user_api="blas"):
        for s in range(0, len(meas), CHUNK):
            cut = slice(s, s + CHUNK)
            A = layout.augmented(meas.q[cut], meas.qd[cut], meas.qdd[cut], meas.tau[cut])   # (n, chunk, p + 1)
            if scale is None:
                rms = np.sqrt(np.mean(A ** 2, axis=(0, 1)))
                scale = np.where(rms > 0, rms, 1.0)
            A /= scale
            for j in range(n):
                G[j] += A[j].T @ A[j]
        R = np.empty_like(G)
        for j in range(n):
            lam, V = np.linalg.eigh(G[j])
            R[j] = (np.sqrt(np.maximum(lam, 0.0))[:, None] * V.T) * scale
    return Compressed(R, len(meas))
