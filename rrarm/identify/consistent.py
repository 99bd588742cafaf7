"""Physically consistent identification of the standard parameters, a semidefinite program solved
with cvxpy (Clarabel; SCS when Clarabel is not installed or fails) (docs/identification.md):

    minimise    ||R [K pi; d] - z|| / ||z||  +  GAMMA ||N^T S^-1 (pi - pi_0)||
    subject to  J_i(pi_i) >= EPSILON I   for every link i      (pseudo-inertia, rrarm.identify.standard)
                d >= 0, Fc >= 0                                (viscous and Coulomb friction)
                Ia >= 0                                        (reflected armature, when declared)
                mx_i >= EPSILON          (planar links: the centre of mass on the link's positive
                                          axis, as a description states it, docs/robots.md)

R, z: the weighted triangular factor of the least-squares problem (rrarm.identify.least_squares),
so the data term is the weighted residual of every sample, exactly, at the size of the parameters.
Norms, not their squares: a conic solver's tolerance then bounds the error of the estimate itself
(a squared cost near 0 would leave its square root, 1e-4 for a tolerance of 1e-8), and the second
term is an exact penalty -- it never moves the fit of a data set that a physical robot explains.
K: theta_b = K pi (rrarm.identify.standard.base_map).  The second term only picks, among the
standard parameters that fit equally well, the ones nearest the robot's description pi_0: N is an
orthonormal basis of the null space of K S (the directions the data cannot see, in the scaled
coordinates S^-1 pi, S per link the mass, mass x length and mass x length^2 of the description),
so it does not pull on the identifiable combinations unless a constraint couples them.
EPSILON keeps every inertia strictly positive definite (rrarm-derive refuses a singular one).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.linalg import null_space

from rrarm.identify.regressor import robot_terms
from rrarm.identify.standard import PLANAR, base_map, is_spatial, link_size, of_parameters, smallest_eigenvalues

GAMMA = 1e-6
EPSILON = 1e-8             # [kg, kg m^2]: the pseudo-inertia's smallest eigenvalue at least this
SOLVERS = ("CLARABEL", "SCS")
# Tighter than the solvers' defaults (Clarabel 1e-8): the program is small (its size is the
# parameters', not the samples'), so the extra iterations cost milliseconds.
OPTIONS = {"CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
           "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000}}


class SolverError(RuntimeError):
    """No conic solver could solve the program."""


@dataclass(frozen=True)
class Consistent:
    pi: np.ndarray            # standard parameters per link
    d: np.ndarray             # the joint terms, block after block (viscous, then the declared Coulomb, offset)
    x: np.ndarray             # [K pi; d]: the base parameters and joint terms of the estimate
    solver: str
    min_eigenvalues: np.ndarray   # per link, of the pseudo-inertia


def scales(robot, pi0: np.ndarray) -> np.ndarray:
    """S per entry of pi: per link m0, m0 l, m0 l^2 with l the radius of gyration of the description."""
    k = link_size(robot)
    out = []
    for i in range(robot.n):
        link = pi0[i * k:(i + 1) * k]
        m = max(float(link[0]), 1e-6)
        if is_spatial(robot):
            length = np.sqrt(max(0.5 * (link[4] + link[7] + link[9]) / m, 1e-8))
            out += [m] + [m * length] * 3 + [m * length ** 2] * 6
        else:
            length = np.sqrt(max(float(link[2]) / m, 1e-8))
            out += [m, m * length, m * length ** 2]
    out += [max(float(v), 1e-6) for v in pi0[robot.n * k:]]      # the reflected armature Ia_i
    return np.array(out)


def pseudo_inertia_expr(cp, pi_link, spatial: bool):
    """J_i as a cvxpy expression of the link's entries (rrarm.identify.standard.pseudo_inertia)."""
    if not spatial:
        m, mx, Izz = pi_link[0], pi_link[1], pi_link[2]
        return cp.bmat([[Izz, mx], [mx, m]])
    m, h = pi_link[0], [pi_link[1], pi_link[2], pi_link[3]]
    XX, XY, XZ, YY, YZ, ZZ = (pi_link[k] for k in range(4, 10))
    half = 0.5 * (XX + YY + ZZ)
    return cp.bmat([[half - XX, -XY, -XZ, h[0]],
                    [-XY, half - YY, -YZ, h[1]],
                    [-XZ, -YZ, half - ZZ, h[2]],
                    [h[0], h[1], h[2], m]])


def solve(robot, R: np.ndarray, z: np.ndarray, terms=None) -> Consistent:
    """The consistent estimate of the standard parameters and the joint terms (module docstring).
    R, z: the triangular factor over x = [theta_b; d1..dn; ...] (terms: the FrictionTerm blocks,
    default the robot's, rrarm.identify.regressor.robot_terms)."""
    import cvxpy as cp
    terms_of = robot_terms(robot) if terms is None else terms
    n_terms = len(terms_of)
    n, k = robot.n, link_size(robot)
    spatial = is_spatial(robot)
    K = base_map(robot)
    pi0 = of_parameters(robot, robot.parameters)
    S = scales(robot, pi0)
    nb, n_pi = K.shape
    N = null_space(K * S)
    norm = max(float(np.linalg.norm(z)), 1e-300)
    u = cp.Variable(n_pi)                    # pi = S u
    terms = cp.Variable(n_terms * n)
    pi = cp.multiply(S, u)
    x = cp.hstack([K @ pi, terms])
    cost = cp.norm((R / norm) @ x - z / norm)
    if N.shape[1]:
        cost = cost + GAMMA * cp.norm(N.T @ (u - pi0 / S))
    cons = [terms[b * n:(b + 1) * n] >= 0 for b, t in enumerate(terms_of) if t.nonnegative]
    if n_pi > n * k:
        cons.append(pi[n * k:] >= 0)
    for i in range(n):
        J = pseudo_inertia_expr(cp, pi[i * k:(i + 1) * k], spatial)
        size = J.shape[0]
        cons.append((J + J.T) / 2 - EPSILON * np.eye(size) >> 0)
        if not spatial:
            cons.append(pi[i * k + PLANAR.index("mx")] >= EPSILON)
    problem = cp.Problem(cp.Minimize(cost), cons)
    failures = []
    for solver in SOLVERS:
        if solver not in cp.installed_solvers():
            failures.append(f"{solver}: not installed")
            continue
        try:
            with warnings.catch_warnings():
                # "optimal_inaccurate" (Clarabel's almost-solved at the tight tolerances) is
                # accepted: its error is far below the data's (docs/identification.md)
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver, **OPTIONS[solver])
        except cp.error.SolverError as exc:
            failures.append(f"{solver}: {exc}")
            continue
        if problem.status in ("optimal", "optimal_inaccurate") and u.value is not None:
            pi_v = S * u.value
            d_v = np.asarray(terms.value, float)
            return Consistent(pi_v, d_v, np.concatenate([K @ pi_v, d_v]), solver,
                              smallest_eigenvalues(robot, pi_v))
        failures.append(f"{solver}: {problem.status}")
    raise SolverError("the consistent identification failed (" + "; ".join(failures) + ")")


def least_squares_standard(robot, theta_b: np.ndarray) -> np.ndarray:
    """The standard parameters nearest the description (in the metric of solve()) whose base
    parameters are theta_b exactly, with no constraint: what an unconstrained estimate says of
    each link, to be checked with smallest_eigenvalues (it need not be physical)."""
    K = base_map(robot)
    pi0 = of_parameters(robot, robot.parameters)
    S = scales(robot, pi0)
    u0 = pi0 / S
    u = u0 + np.linalg.pinv(K * S) @ (theta_b - K @ pi0)
    return S * u
