"""What sampling does to a loop, measured on rrarm's sampled-data runs and checked against theory:

- as the rate grows the sampled loop converges to the continuous one at the first order of a
  zero-order hold (the error halves with the period): every measured order within ORDER_TOL of 1,
  and the finest error predicted by the order measured on the two coarsest rates within the same
  tolerance (a factor 2^ORDER_TOL per halving);
- the largest stable K_D of PD with gravity compensation on the paper's arm, found by bisection on
  the nonlinear sampled runs, equals that of the linearised loop (H(q_d) e'' = -K_P e - K_D e',
  exact zero-order-hold discretisation by SciPy's expm, the delay line as extra states, spectral
  radius 1) within 5 %; one period of delay about halves it.
The runs use CasADi's evaluation (compiled=False: short horizons, one loop per rate and delay).
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from rrarm import ArmParameters, RRArm
from rrarm.control import PD
from rrarm.sim.plants import ArmPlant
from rrarm.sim.references import Setpoint
from rrarm.sim.sampling import Sampling
from rrarm.sim.simulate import SimulationDiverged, simulate
from tests.scenarios.test_reference_stepper import cases

ZOH_ORDER = 1.0          # a zero-order hold of the torque: global error O(T)
ORDER_TOL = 0.1


def test_sampled_loop_converges_to_the_continuous_one_at_first_order():
    plant, _, controller, reference, _, _, _ = cases()["adaptive"]
    dt, kw = 2.5e-4, {"t_final": 1.0, "output_dt": 0.02, "compiled": False}
    cont = simulate(plant, controller, reference, dt=dt, **kw)
    errors = []
    for rate in (500.0, 1000.0, 2000.0, 4000.0):
        run = simulate(plant, controller, reference, dt=dt, control=Sampling(rate), **kw)
        errors.append(max(np.abs(run.q - cont.q).max(), np.abs(run.xc - cont.xc).max()))
    errors = np.array(errors)
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all(np.abs(orders - ZOH_ORDER) < ORDER_TOL), orders
    halvings = len(errors) - 2
    predicted = errors[1] * 2.0 ** (-orders[0] * halvings)
    assert abs(np.log2(errors[-1] / predicted)) <= ORDER_TOL * halvings, (errors, orders)


Q_D, K_P, OFFSET = np.array([0.3, 0.5]), 20.0, 1e-3


def linear_limit(T: float, delay: int) -> float:
    """The largest K_D (K_D I) for which the linearised sampled loop is stable."""
    H = RRArm().H(Q_D)
    A = np.zeros((4, 4))
    A[:2, 2:] = np.eye(2)
    B = np.vstack([np.zeros((2, 2)), np.linalg.inv(H)])
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((2, 6))]]) * T)
    Phi, Gam = M[:4, :4], M[:4, 4:]

    def radius(kd):
        K = np.hstack([K_P * np.eye(2), kd * np.eye(2)])
        N = 4 * (delay + 1)                   # (x_k, x_(k-1), ..., x_(k-d)), u_k = -K x_(k-d)
        F = np.zeros((N, N))
        F[:4, :4] += Phi
        F[:4, 4 * delay:4 * delay + 4] -= Gam @ K
        for j in range(delay):
            F[4 * (j + 1):4 * (j + 2), 4 * j:4 * j + 4] = np.eye(4)
        return np.abs(np.linalg.eigvals(F)).max()

    lo, hi = 1.0, 1e4
    assert radius(lo) < 1 < radius(hi)
    while hi / lo > 1 + 1e-9:
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if radius(mid) < 1 else (lo, mid)
    return lo


def measured_limit(rate: float, delay: int) -> float:
    """The largest K_D for which the sampled run from 1 mrad off the setpoint stays within 2 mrad
    and ends within 1 mrad (3 s), by bisection to 0.5 %."""
    plant = ArmPlant(ArmParameters(), q0=tuple(Q_D + [OFFSET, -OFFSET]), qd0=(0.0, 0.0))

    def stable(kd):
        pd = PD(K_P * np.eye(2), kd * np.eye(2), True, ArmParameters())
        try:
            run = simulate(plant, pd, Setpoint(tuple(Q_D)), t_final=3.0, dt=1e-3, output_dt=0.02, compiled=False,
                           control=Sampling(rate, delay_samples=delay))
        except SimulationDiverged:
            return False
        e = np.abs(run.e).max(axis=1)
        return e.max() <= 2 * OFFSET and e[-len(e) // 4:].max() < OFFSET

    lo, hi = 1.0, 1e4
    assert stable(lo) and not stable(hi)
    while hi / lo > 1.005:
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("rate", [50.0, 200.0])
def test_largest_stable_K_D_is_the_linear_theory_and_a_delay_lowers_it(rate):
    limits = {}
    for delay in (0, 1):
        theory, measured = linear_limit(1 / rate, delay), measured_limit(rate, delay)
        assert measured == pytest.approx(theory, rel=0.05), (rate, delay, measured, theory)
        limits[delay] = measured
    assert limits[1] < 0.6 * limits[0]
