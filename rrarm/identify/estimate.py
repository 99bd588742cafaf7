"""One identification: measurements of a robot -> OLS, WLS and the physically consistent estimate
(docs/identification.md).

    from rrarm.identify import identify, read_measurements
    result = identify("planar3", read_measurements("data.csv", 3))
    result.ols.x, result.wls.std, result.consistent.pi, result.parameters, result.theta_hat0
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from rrarm.identify import consistent as sdp
from rrarm.identify.data import Measurements
from rrarm.identify.derivatives import DEFAULT_CUTOFF_HZ, complete
from rrarm.identify.least_squares import Estimate, ordinary, weighted
from rrarm.identify.regressor import Layout, compress
from rrarm.identify.standard import link_size, smallest_eigenvalues, standard_names, to_parameters
from rrarm.model.robot import Robot

PHYSICAL_TOL = -1e-12      # a pseudo-inertia eigenvalue or a friction below this is not physical (rounding)


@dataclass
class Identification:
    robot: Robot                    # the description the identification starts from (geometry, prior)
    layout: Layout
    ols: Estimate
    wls: Estimate
    consistent: sdp.Consistent
    samples: int

    @property
    def names(self) -> list[str]:
        return self.layout.names

    @cached_property
    def ols_standard(self) -> np.ndarray:
        """The unconstrained standard parameters of the OLS base estimate (consistent.least_squares_standard)."""
        return sdp.least_squares_standard(self.robot, self.ols.x[:self.layout.n_base])

    def ols_physical(self) -> bool:
        """Whether the OLS estimate is physical: its standard parameters' pseudo-inertias positive
        semi-definite and its friction non-negative."""
        d = self.ols.x[self.layout.n_base:self.layout.n_base + self.robot.n]
        return bool(smallest_eigenvalues(self.robot, self.ols_standard).min() >= PHYSICAL_TOL and d.min() >= PHYSICAL_TOL)

    @cached_property
    def parameters(self) -> dict[str, float]:
        """The consistent estimate as the robot's physical parameters by name."""
        return to_parameters(self.robot, self.consistent.pi, self.consistent.d, self.layout.term_names)

    @cached_property
    def identified(self) -> Robot:
        """The robot with the consistent estimate."""
        return self.robot.with_parameters(**self.parameters)

    @property
    def theta_hat0(self) -> np.ndarray:
        """theta of the consistent estimate, in the robot's theta order (a scenario's theta_hat0)."""
        return self.identified.theta

    def predict(self, meas: Measurements, estimate: str = "consistent") -> np.ndarray:
        """tau : (N, n) predicted by one of the estimates ("ols", "wls", "consistent")."""
        x = self.consistent.x if estimate == "consistent" else getattr(self, estimate).x
        return self.layout.predict(x, meas)

    def standard_table(self) -> list[dict]:
        """Per link: the consistent standard parameters, the OLS ones, and their pseudo-inertias'
        smallest eigenvalues."""
        names, k = standard_names(self.robot), link_size(self.robot)
        eig_c = smallest_eigenvalues(self.robot, self.consistent.pi)
        eig_o = smallest_eigenvalues(self.robot, self.ols_standard)
        out = []
        for i in range(self.robot.n):
            cut = slice(i * k, (i + 1) * k)
            out.append({"link": i + 1,
                        "consistent": dict(zip(names[cut], map(float, self.consistent.pi[cut]))),
                        "ols": dict(zip(names[cut], map(float, self.ols_standard[cut]))),
                        "pseudo_inertia_min_eigenvalue": {"consistent": float(eig_c[i]), "ols": float(eig_o[i])},
                        "physical": {"consistent": bool(eig_c[i] >= PHYSICAL_TOL),
                                     "ols": bool(eig_o[i] >= PHYSICAL_TOL)}})
        return out


def identify(robot, meas: Measurements, derivatives: str = "butterworth",
             cutoff_hz: float = DEFAULT_CUTOFF_HZ) -> Identification:
    """Identify `robot` (a Robot, or what Robot.load takes: its geometry and the description's
    parameters as the prior) from measurements; missing qd / qdd by filtered differentiation."""
    robot = robot if isinstance(robot, Robot) else Robot.load(robot)
    if meas.n != robot.n:
        raise ValueError(f"the measurements have {meas.n} joints, robot {robot.name} has {robot.n}")
    meas = complete(meas, derivatives, cutoff_hz)
    layout = Layout(robot)
    comp = compress(layout, meas)
    ols = ordinary(comp, layout.names)
    wls = weighted(comp, layout.names, ols)
    cons = sdp.solve(robot, wls.R, wls.z, terms=layout.terms)
    return Identification(robot, layout, ols, wls, cons, len(meas))
