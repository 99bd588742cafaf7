"""A spatial robot's derivation (derive/spatial/dynamics.py) as the planar pipeline's Derivation
offers it to derive/write.py: ``functions()`` (the same names, inputs, outputs and manifest keys
as the planar robots where the meaning is the same) and ``manifest_extra()``.

Functions (p = per link m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz, then d1..dn, then the declared
joint terms Im, gear, Fc, offset, eps of derive/joints.py; with Coulomb friction or offsets also F(qd, p)):
    H(q, p), C(q, qd, p), G(q, p), D(p), Y / Y_friction / Y_b(q, qd, qrd, qrdd, p),
    theta / theta_friction / theta_b(p), fk(q, p) -> x (3,) tip position, pose(q, p) -> T (4x4),
    J(q, p) -> (6, n) [linear; angular] in the base frame, Jdot(q, qd, p), inverse_dynamics(q, qd, qdd, p)
    (RNEA + D qd), forward_dynamics(q, qd, tau, p) (qdd at tau_net = tau - D qd - F(qd): the ABA or
    the LDL^T solve, derive/spatial/dynamics.py);
    with square task coordinates (derive/spatial/task.py) task_x(q, p), task_J(q, p), task_Jdot(q, qd, p).
"""
from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..shared import robot_prefix
from .base import BaseParameters, base_parameters
from .dynamics import THETA_TEXT, SpatialDynamics, derive_spatial, theta_of_parameters
from .model import SpatialRobot, parameter_names, theta_names
from .task import task_entry, task_rows

LEMMA_POINTS, LEMMA_TOL = 20, 1e-10


class SpatialDerivation:
    def __init__(self, robot: SpatialRobot):
        self.description = robot
        self.robot = robot
        self.n = robot.n
        self.prefix = robot_prefix(robot.name)
        self.dyn: SpatialDynamics = derive_spatial(robot)
        n = self.n
        self.terms = terms = robot.joint_terms
        names = parameter_names(n, terms)
        self.p = ca.SX.sym("p", len(names))
        by_name = {k: self.p[i] for i, k in enumerate(names)}

        def block(symbol):
            return ca.vertcat(*(by_name[f"{symbol}{i}"] for i in range(1, n + 1)))

        theta_p = theta_of_parameters(n, self.p[:10 * n])
        if terms.armature is not None:          # the reflected armature Ia_i = Im_i gear_i^2
            theta_p = ca.vertcat(theta_p, block("Im") * block("gear") ** 2)
        self.theta_p = theta_p
        self.d = block("d")
        # The friction blocks after d (Fc, offset) and F(qd) = Fc tanh(qd / eps) + offset.
        self.friction_extra, F, qd = [], ca.SX.zeros(n), self.dyn.qd
        if terms.coulomb is not None:
            self.friction_extra.append(block("Fc"))
            F = F + block("Fc") * ca.tanh(qd / by_name["eps"])
        if terms.offset is not None:
            self.friction_extra.append(block("offset"))
            F = F + block("offset")
        self.F = F

    def _of_p(self, expr):
        """expr(theta) at theta = theta(p)."""
        return ca.substitute(expr, self.dyn.theta, self.theta_p)

    def _fn(self, name, inputs: dict, outputs: dict) -> ca.Function:
        # ca.cse merges the equal subexpressions that differentiation creates (C: -45 % operations).
        outs = [ca.cse(ca.densify(ca.SX(e))) for e in outputs.values()]
        f = ca.Function(self.prefix + name, list(inputs.values()), outs, list(inputs), list(outputs))
        if f.has_free():
            raise ValueError(f"{self.prefix + name}: free symbols {f.get_free()}")
        return f

    @cached_property
    def Y_state(self) -> ca.Function:
        d = self.dyn
        return ca.Function("Y", [d.q, d.qd, d.qrd, d.qrdd], [d.Y])

    @cached_property
    def base(self) -> BaseParameters:
        return base_parameters(self.Y_state, self.n)

    def forward_dynamics(self) -> ca.Function:
        """forward_dynamics(q, qd, tau, p) -> qdd: the dynamics' qdd(tau_net) at tau_net = tau - D qd - F(qd)."""
        d = self.dyn
        tau = ca.SX.sym("tau", self.n)
        qdd = ca.substitute(d.qdd_forward, ca.vertcat(d.theta, d.tau_net),
                            ca.vertcat(self.theta_p, tau - ca.mtimes(ca.diag(self.d), d.qd) - self.F))
        return self._fn("forward_dynamics", {"q": d.q, "qd": d.qd, "tau": tau, "p": self.p}, {"qdd": qdd})

    def functions(self) -> list[ca.Function]:
        d, n, p = self.dyn, self.n, self.p
        q, qd, qdd, qrd, qrdd = d.q, d.qd, d.qdd, d.qrd, d.qrdd
        D = ca.diag(self.d)
        base = self.base
        n_theta = self.theta_p.numel()
        Y_b = d.Y[:, list(base.independent)]
        theta_b = ca.mtimes(ca.DM(base.matrix(n_theta)), self.theta_p)
        extra = self.friction_extra
        # d(D qrd + F)/d(d, Fc, offset): diag(qrd), diag(tanh(qd / eps)), E (derive/regressor.py's planar twin)
        Y_f = ca.horzcat(d.Y, ca.jacobian(ca.mtimes(D, qrd) + self.F, ca.vertcat(self.d, *extra)))
        state_r = {"q": q, "qd": qd, "qrd": qrd, "qrdd": qrdd, "p": p}
        H = self._fn("H", {"q": q, "p": p}, {"H": self._of_p(d.H)})
        C = self._fn("C", {"q": q, "qd": qd, "p": p}, {"C": self._of_p(d.C)})
        G = self._fn("G", {"q": q, "p": p}, {"G": self._of_p(d.G)})
        Df = self._fn("D", {"p": p}, {"D": D})
        funcs = [
            H, C, G, Df,
            self._fn("Y", state_r, {"Y": d.Y}),
            self._fn("Y_friction", state_r, {"Y": Y_f}),
            self._fn("Y_b", state_r, {"Y_b": Y_b}),
            self._fn("theta", {"p": p}, {"theta": self.theta_p}),
            self._fn("theta_friction", {"p": p}, {"theta": ca.vertcat(self.theta_p, self.d, *extra)}),
            self._fn("theta_b", {"p": p}, {"theta_b": theta_b}),
            self._fn("fk", {"q": q, "p": p}, {"x": d.pose[:3, 3]}),
            self._fn("pose", {"q": q, "p": p}, {"T": d.pose}),
            self._fn("J", {"q": q, "p": p}, {"J": d.J}),
            self._fn("Jdot", {"q": q, "qd": qd, "p": p}, {"Jdot": d.Jdot}),
            self._fn("inverse_dynamics", {"q": q, "qd": qd, "qdd": qdd, "p": p},
                     {"tau": self._of_p(d.tau) + ca.mtimes(D, qd) + self.F}),
        ]
        funcs.append(self.forward_dynamics())
        if extra:
            funcs.append(self._fn("F", {"qd": qd, "p": p}, {"F": self.F}))
        rows = task_rows(self.robot)
        if rows is not None:
            funcs += [self._fn("task_x", {"q": q, "p": p}, {"x": d.pose[:3, 3]}),
                      self._fn("task_J", {"q": q, "p": p}, {"J": d.J[rows, :]}),
                      self._fn("task_Jdot", {"q": q, "qd": qd, "p": p}, {"Jdot": d.Jdot[rows, :]})]
        return funcs

    def lemmas(self, funcs) -> dict:
        """The identities of derive/lemmas.py, checked numerically with the emitted Functions at
        LEMMA_POINTS random states and physical parameters (random masses, centres of mass and
        positive definite inertias), relative tolerance LEMMA_TOL:
        Y theta == H qrdd + C qrd + G (and with friction: + D qrd + F), Hdot - 2C skew (Hdot by the exact
        derivative of the H graph along qd), H == H^T."""
        f = {fn.name().removeprefix(self.prefix): fn for fn in funcs}
        n = self.n
        Hdot = ca.Function("Hdot", [self.dyn.q, self.dyn.qd, self.p],
                           [ca.reshape(ca.mtimes(ca.jacobian(ca.vec(self._of_p(self.dyn.H)), self.dyn.q), self.dyn.qd), n, n)])
        rng = np.random.default_rng(7)
        ok = {"regressor_identity": True, "regressor_identity_friction": True, "skew_symmetry": True,
              "inertia_symmetric": True}

        def close(a, b):
            return np.abs(a - b).max() <= LEMMA_TOL * max(1.0, np.abs(b).max())

        for _ in range(LEMMA_POINTS):
            p = random_parameters(n, rng, self.terms)
            q, qd, qrd, qrdd = rng.uniform(-np.pi, np.pi, (4, n))
            H, C, G = (np.array(f["H"](q, p)), np.array(f["C"](q, qd, p)), np.array(f["G"](q, p)).ravel())
            D = np.array(f["D"](p))
            Fq = np.array(f["F"](qd, p)).ravel() if "F" in f else 0.0
            tau_r = H @ qrdd + C @ qrd + G
            Y, th = np.array(f["Y"](q, qd, qrd, qrdd, p)), np.array(f["theta"](p)).ravel()
            Yf, thf = np.array(f["Y_friction"](q, qd, qrd, qrdd, p)), np.array(f["theta_friction"](p)).ravel()
            N = np.array(Hdot(q, qd, p)) - 2 * C
            ok["regressor_identity"] &= bool(close(Y @ th, tau_r))
            ok["regressor_identity_friction"] &= bool(close(Yf @ thf, tau_r + D @ qrd + Fq))
            ok["skew_symmetry"] &= bool(np.abs(N + N.T).max() <= LEMMA_TOL * max(1.0, np.abs(C).max()))
            ok["inertia_symmetric"] &= bool(np.array_equal(H, H.T))
        return ok

    def manifest_extra(self, funcs) -> dict:
        r, n = self.robot, self.n
        terms = self.terms
        names = parameter_names(n, terms)
        constraints = {k: "positive" if k[0] == "m" else "nonnegative" if k[0] == "d" else "real"
                       for k in parameter_names(n)}
        constraints.update(terms.constraints())
        theta = [t.format(i=i) for i in range(1, n + 1) for t in THETA_TEXT]
        if terms.armature is not None:
            theta += [f"Im{i}*gear{i}**2" for i in range(1, n + 1)]
        friction = [f"d{i}" for i in range(1, n + 1)] + terms.friction_names()[n:]
        defaults = r.defaults()
        return {
            "n": n, "links": n, "kind": "spatial", "joint_types": list(r.joint_types),
            "parameters": names, "parameter_constraints": constraints,
            # Per link: its mass, centre of mass (in the link frame) and inertia tensor about the
            # centre of mass (xx xy xz yy yz zz, link axes), for the runtime's physical-consistency
            # check (rrarm/model/physical.py).
            "bodies": [{"link": i, "mass": f"m{i}", "com": [f"c{a}{i}" for a in "xyz"],
                        "inertia": [f"I{k}{i}" for k in ("xx", "xy", "xz", "yy", "yz", "zz")]}
                       for i in range(1, n + 1)],
            "theta_kind": "standard", "theta": theta, "theta_names": theta_names(n, terms),
            "theta_friction": theta + friction,
            "theta_friction_names": theta_names(n, terms) + friction,
            "theta_b": self.base.expressions(len(theta)), "base_columns": list(self.base.independent),
            "lemmas": self.lemmas(funcs),
            "lemmas_method": (f"numeric: the emitted Functions at {LEMMA_POINTS} random states and parameters, "
                              f"relative tolerance {LEMMA_TOL:g} (derive/spatial/pipeline.py)"),
            "task": task_entry(self.robot, {fn.name().removeprefix(self.prefix): fn for fn in funcs}),
            "payload": {"model": "point mass at the origin of the last link's frame (the tip frame)",
                        "link": n, "mass": f"m{n}", "com": [f"cx{n}", f"cy{n}", f"cz{n}"],
                        "inertia": [f"I{k}{n}" for k in ("xx", "xy", "xz", "yy", "yz", "zz")]},
            "spatial": {"source": r.source, "gravity": [float(g) for g in r.gravity],
                        # forward_dynamics' method, the shorter (derive/spatial/dynamics.py), and the
                        # SX operations of both (over q, qd, tau_net, theta)
                        "forward_dynamics": {"method": self.dyn.forward_method,
                                             "operations": self.dyn.forward_operations},
                        "joints": [{"type": j.kind, "A": np.asarray(j.A).tolist(), "axis": np.asarray(j.axis).tolist(),
                                    "B": np.asarray(j.B).tolist()} for j in r.joints],
                        "tip": "origin of the last link's frame L_n",
                        **({"urdf": r.urdf} if r.urdf is not None else {})},
            "name": r.name, "title": r.title, "defaults": defaults,
            **({"joint_terms": terms.manifest()} if terms.declared else {}),
        }


def random_parameters(n: int, rng, terms=None) -> np.ndarray:
    """Physical parameters p of a random physical robot: per link m > 0, c, I_C symmetric positive
    definite with the triangle inequality (R diag(a) R^T, a from sums of squares), d >= 0; the
    declared joint terms (``terms``, derive/joints.py) in their ranges: Im, Fc >= 0, gear, eps > 0."""
    p = []
    for _ in range(n):
        x = rng.uniform(0.1, 1.0, 3) ** 2
        a = np.array([x[1] + x[2], x[0] + x[2], x[0] + x[1]])     # principal moments of a mass cloud
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        I = Q @ np.diag(a) @ Q.T
        p += [rng.uniform(0.5, 5.0), *rng.uniform(-0.3, 0.3, 3), I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]]
    p += list(rng.uniform(0, 1, n))
    if terms is not None:
        ranges = {"Im": (0.0, 1e-3), "gear": (1.0, 100.0), "Fc": (0.0, 2.0), "offset": (-1.0, 1.0), "eps": (0.05, 1.0)}
        p += [rng.uniform(*ranges[k.rstrip("0123456789")]) for k in terms.parameter_names()]
    return np.array(p)
