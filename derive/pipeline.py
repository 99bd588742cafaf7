"""The whole derivation of a robot, as one object the CLI, the tests and the benchmarks share:
``derive_robot(description)`` for a description file's robot, ``derive_chain(n)`` for the
n-link revolute chain with theta of eq. 22 (the paper's parametrisation)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from .base_params import BaseParameters, derive_base_parameters
from .chain import PlanarChain, chain_of, planar_chain
from .functions import build_functions
from .shared import PREFIX, robot_prefix
from .lagrange import Dynamics, derive_dynamics
from .lemmas import robot_lemmas
from .regressor import Regressor, derive_regressor, derive_standard_regressor, with_friction
from .task import TaskSpace, refusal, task_space


@dataclass(frozen=True)
class Derivation:
    chain: PlanarChain
    dynamics: Dynamics
    regressor: Regressor            # theta (eq. 22 or standard), no friction
    regressor_friction: Regressor   # theta followed by d_1..d_n
    base: BaseParameters
    description: object = None      # derive.description.RobotDescription, when derived from one

    @property
    def state_symbols(self) -> list:
        """q, qd, qrd, qrdd: the arguments of Y."""
        c, r = self.chain, self.regressor
        return [*c.q, *c.qd, *r.qrd, *r.qrdd]

    @property
    def prefix(self) -> str:
        return robot_prefix(self.description.name) if self.description is not None else PREFIX

    @cached_property
    def task(self) -> TaskSpace | None:
        """The square task coordinates of operational-space control (derive/task.py), or None."""
        return task_space(self.dynamics)

    def functions(self):
        return build_functions(self.dynamics, self.regressor, self.regressor_friction, self.base, self.prefix,
                               self.task)

    def manifest_extra(self) -> dict:
        c, reg, reg_f = self.chain, self.regressor, self.regressor_friction
        positive = {str(s) for s in (*c.m, *c.L, *c.lc, *c.gear, *c.eps)}
        real = {str(s) for s in c.offset}
        extra = {
            "n": c.n,
            "links": c.n,
            "joint_types": list(c.joints),
            "parameters": list(c.parameter_names),
            "parameter_constraints": {name: "positive" if name in positive else "real" if name in real
                                      else "nonnegative" for name in c.parameter_names},
            # Per link: which parameters are its mass, centre of mass (lc_i along the link) and
            # inertia (I_i about the centre of mass, normal to the plane): the runtime's
            # physical-consistency check reads them (rrarm/model/physical.py).
            "bodies": [{"link": i + 1, "mass": str(c.m[i]), "com": [str(c.lc[i])], "inertia": [str(c.I[i])]}
                       for i in range(c.n)],
            "theta_kind": reg.kind,
            "theta": [str(e) for e in reg.theta_expr],
            "theta_names": list(reg.names),
            "theta_friction": [str(e) for e in reg_f.theta_expr],
            "theta_friction_names": list(reg_f.names),
            "theta_b": [str(e) for e in self.base.theta_b],
            "base_columns": list(self.base.independent),
            "lemmas": robot_lemmas(self),
            "task": self.task.manifest() if self.task is not None else {"refused": refusal(c)},
        }
        if self.description is not None:
            d = self.description
            extra.update(name=d.name, title=d.title, defaults=d.defaults())
            if d.terms.declared:
                extra["joint_terms"] = d.terms.manifest()
        return extra


def _derive(chain: PlanarChain, kind: str, description=None) -> Derivation:
    dyn = derive_dynamics(chain)
    reg = derive_regressor(dyn, friction=False) if kind == "paper" else derive_standard_regressor(dyn)
    reg_f = with_friction(reg, dyn)
    geometry = [*chain.L, chain.g] if kind == "standard" else []
    base = derive_base_parameters(reg, [*chain.q, *chain.qd, *reg.qrd, *reg.qrdd], geometry)
    return Derivation(chain, dyn, reg, reg_f, base, description)


def derive_chain(n: int, theta: str = "paper") -> Derivation:
    """The n-link revolute chain (theta 'paper': eq. 22's products; 'standard')."""
    return _derive(planar_chain(n), theta)


def derive_robot(description) -> Derivation:
    """The derivation of a derive.description.RobotDescription."""
    return _derive(chain_of(description), description.theta, description)
