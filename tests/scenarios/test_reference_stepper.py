"""The compiled closed loop against a plain NumPy RK4 stepper written here from the textbook
equations (the module docstrings of rrarm.control and docs/design.md §3), independent of CasADi:
the arm enters only through rrarm.RRArm()'s per-call methods (forward_dynamics, H, C, G, D, Y),
every control law, reference model, pulse train and the RK4 scheme itself are re-typed in NumPy.

Both run the same horizon (2 s, dt = 1e-3, samples every 1e-2) and must agree to 1e-9 relative to
each signal's scale: they do the same arithmetic, so only rounding differs (measured ~1e-14).
Gains are deliberately non-diagonal and non-symmetric, initial states non-zero and the pulse
trains switch inside the horizon, so that a transposed matrix, a swapped state or a pulse edge on
the wrong side all show.  simulate(..., compiled=False) (CasADi's VM) must equal the compiled run.
"""
from __future__ import annotations

import math
from functools import lru_cache
import warnings

import numpy as np
import pytest

from rrarm import ArmParameters, RRArm
from rrarm.control import (PD, PID, TABLE_II, ComputedTorque, LinearMRAC, ModelReference, PIDBlock,
                               ReferenceModel, SlotineLi, Sum)
from rrarm.sim.plants import ArmPlant, LinearPlant
from rrarm.sim.references import Pulse, PulseTrains, Setpoint, Sinusoid
from rrarm.sim.simulate import ParameterEvent, simulate

T_FINAL, DT, OUTPUT_DT = 2.0, 1e-3, 1e-2
TOL = 1e-9


# -- references ---------------------------------------------------------------------------------
class NpSinusoid:
    def __init__(self, A=(0.4, -0.5), w=(0.4 * math.pi, 0.5 * math.pi)):
        self.A, self.w = np.array(A), np.array(w)

    def __call__(self, t):
        A, w = self.A, self.w
        return {"q_d": A * np.sin(w * t), "qd_d": A * w * np.cos(w * t), "qdd_d": -A * w**2 * np.sin(w * t)}


class NpSetpoint:
    def __init__(self, q_d):
        self.q_d = np.array(q_d, float)

    def __call__(self, t):
        return {"q_d": self.q_d.copy(), "qd_d": np.zeros(2), "qdd_d": np.zeros(2)}


def np_pulse(p: Pulse, t: float) -> float:
    """low until delay; then high during the first `width` seconds of every period."""
    on = t >= p.delay and math.fmod(t - p.delay, p.period) < p.width
    return p.high if on else p.low


class NpPulses:
    def __init__(self, r1: Pulse, r2: Pulse):
        self.r1, self.r2 = r1, r2

    def __call__(self, t):
        return {"r": np.array([np_pulse(self.r1, t), np_pulse(self.r2, t)])}


# -- plants ---------------------------------------------------------------------------------------
class NpArm:
    """xdot = (qd, H^-1 (tau - C qd - D qd - G)) through RRArm.forward_dynamics; the arm may be
    swapped at a step index (a payload grasped)."""

    def __init__(self, params: ArmParameters, x0, swap=None):
        self.arm, self.x0 = RRArm(params), np.array(x0, float)
        self.swap = swap             # (step index, new ArmParameters)

    def at_step(self, n):
        if self.swap is not None and n >= self.swap[0]:
            return RRArm(self.swap[1])
        return self.arm

    def f(self, n, x, tau):
        arm = self.at_step(n)
        return np.concatenate([x[2:4], arm.forward_dynamics(x[0:2], x[2:4], tau)])


class NpLinear:
    """y_j'' = -a1 y_j' - a0 y_j + b u_j, eq. 25, both joints."""

    def __init__(self, a1, a0, b, x0):
        self.a1, self.a0, self.b, self.x0 = a1, a0, b, np.array(x0, float)

    def f(self, n, x, u):
        y, yd = x[0:2], x[2:4]
        return np.concatenate([yd, -self.a1 * yd - self.a0 * y + self.b * u])


# -- control laws (law(t, q, qd, xc, ref) -> tau, xc_dot) ------------------------------------------
class NpComputedTorque:
    n = 0

    def __init__(self, K_P, K_D, belief: ArmParameters):
        self.K_P, self.K_D, self.arm = np.array(K_P), np.array(K_D), RRArm(belief)

    def law(self, t, q, qd, xc, ref):
        e, ed = q - ref["q_d"], qd - ref["qd_d"]
        v = ref["qdd_d"] - self.K_D @ ed - self.K_P @ e
        a = self.arm
        return a.H(q) @ v + a.C(q, qd) @ qd + a.D @ qd + a.G(q), np.zeros(0)


class NpPD:
    n = 0

    def __init__(self, K_P, K_D, belief: ArmParameters):
        self.K_P, self.K_D, self.arm = np.array(K_P), np.array(K_D), RRArm(belief)

    def law(self, t, q, qd, xc, ref):
        return -self.K_P @ (q - ref["q_d"]) - self.K_D @ qd + self.arm.G(q), np.zeros(0)


class NpSlotineLi:
    """s = edot + lam e, qrd = qd_d - lam e, qrdd = qdd_d - lam edot; tau = Y theta_hat - K_D s,
    theta_hat' = -Gamma Y^T s."""

    def __init__(self, K_D, lam, Gamma, friction=False):
        self.K_D, self.lam, self.Gamma = np.array(K_D), np.array(lam), np.array(Gamma)
        self.friction, self.n = friction, len(Gamma)
        self.arm = RRArm()

    def law(self, t, q, qd, xc, ref):
        e, ed = q - ref["q_d"], qd - ref["qd_d"]
        qrd, qrdd = ref["qd_d"] - self.lam @ e, ref["qdd_d"] - self.lam @ ed
        s = qd - qrd
        Y = (self.arm.Y_friction if self.friction else self.arm.Y)(q, qd, qrd, qrdd)
        return Y @ xc - self.K_D @ s, -self.Gamma @ (Y.T @ s)


class NpPID:
    """Per block: u = Kp x + Ki z_i + Kd N (x - z_f), z_i' = x, z_f' = N (x - z_f); blocks q1, q2
    on the position errors, qd1, qd2 on the velocity errors; joint i sums blocks qi and qdi."""

    n = 8
    order = ("q1", "q2", "qd1", "qd2")

    def __init__(self, blocks):
        self.blocks = blocks

    def law(self, t, q, qd, xc, ref):
        e, ed = q - ref["q_d"], qd - ref["qd_d"]
        x_in = {"q1": e[0], "q2": e[1], "qd1": ed[0], "qd2": ed[1]}
        tau, dot = np.zeros(2), np.zeros(8)
        for k, name in enumerate(self.order):
            b, x = self.blocks[name], x_in[name]
            zi, zf = xc[2 * k], xc[2 * k + 1]
            tau[int(name[-1]) - 1] += b.Kp * x + b.Ki * zi + b.Kd * b.N * (x - zf)
            dot[2 * k], dot[2 * k + 1] = x, b.N * (x - zf)
        return tau, dot


class NpLinearMRAC:
    """Per joint: u = k . (y, yd, r), e = (y - y_m, yd - yd_m), k' = -gamma phi e^T P b with
    A_m^T P + P A_m = -Q solved here by vectorisation (not scipy)."""

    n = 6

    def __init__(self, gamma, Q, a_m1, a_m0):
        Am = np.array([[0.0, 1.0], [-a_m0, -a_m1]])
        # vec(A^T P + P A) = (I kron A^T + A^T kron I) vec(P), column-major vec
        M = np.kron(np.eye(2), Am.T) + np.kron(Am.T, np.eye(2))
        P = np.linalg.solve(M, -np.asarray(Q, float).flatten(order="F")).reshape(2, 2, order="F")
        assert np.allclose(Am.T @ P + P @ Am, -np.asarray(Q)) and np.all(np.linalg.eigvalsh((P + P.T) / 2) > 0)
        self.gamma, self.Pb = gamma, P @ np.array([0.0, 1.0])

    def law(self, t, q, qd, xc, ref):
        u, dot = np.zeros(2), np.zeros(6)
        for j in range(2):
            k = xc[3 * j:3 * j + 3]
            phi = np.array([q[j], qd[j], ref["r"][j]])
            e = np.array([q[j] - ref["q_d"][j], qd[j] - ref["qd_d"][j]])
            u[j] = k @ phi
            dot[3 * j:3 * j + 3] = -self.gamma * phi * (e @ self.Pb)
        return u, dot


class NpSum:
    def __init__(self, *parts):
        self.parts, self.n = parts, sum(p.n for p in parts)

    def law(self, t, q, qd, xc, ref):
        tau, dots, k = np.zeros(2), [], 0
        for p in self.parts:
            tau_p, dot_p = p.law(t, q, qd, xc[k:k + p.n], ref)
            tau, k = tau + tau_p, k + p.n
            dots.append(dot_p)
        return tau, np.concatenate(dots)


class NpModelReference:
    """x_m = (y_m1, y_m2, yd_m1, yd_m2): ydd_m = -a_m1 yd_m - a_m0 y_m + b_m r; the inner law tracks
    q_d = y_m, qd_d = yd_m, qdd_d = ydd_m."""

    def __init__(self, inner, a_m1=8.0, a_m0=25.0, b_m=1.0):
        self.inner, self.a_m1, self.a_m0, self.b_m = inner, a_m1, a_m0, b_m
        self.n = 4 + inner.n

    def desired(self, xc, ref):
        y, yd = xc[0:2], xc[2:4]
        return {"q_d": y, "qd_d": yd, "qdd_d": -self.a_m1 * yd - self.a_m0 * y + self.b_m * ref["r"]}

    def law(self, t, q, qd, xc, ref):
        des = {**ref, **self.desired(xc, ref)}
        tau, inner_dot = self.inner.law(t, q, qd, xc[4:], des)
        return tau, np.concatenate([des["qd_d"], des["qdd_d"], inner_dot])


# -- the stepper ----------------------------------------------------------------------------------
def np_simulate(plant, law, reference, xc0, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT, tau_max=None):
    """Classical RK4 on x = (x_plant, x_controller), t = n dt; one sample every output_dt.
    Returns t, X (N, nx), tau (N, 2) with tau the (saturated) law at the samples."""
    k = round(output_dt / dt)
    n_samples = round(t_final / output_dt)
    lim = None if tau_max is None else np.broadcast_to(np.asarray(tau_max, float), (2,))

    def control(t, x):
        ref = reference(t)
        tau, xc_dot = law(t, x[0:2], x[2:4], x[4:], ref)
        if lim is not None:
            tau = np.minimum(np.maximum(tau, -lim), lim)
        return tau, xc_dot

    def f(n, t, x):
        tau, xc_dot = control(t, x)
        return np.concatenate([plant.f(n, x, tau), xc_dot])

    x = np.concatenate([plant.x0, np.asarray(xc0, float)])
    X, T, TAU = [x], [0.0], [control(0.0, x)[0]]
    n = 0
    h = dt
    for _ in range(n_samples):
        for _ in range(k):
            t = n * dt
            k1 = f(n, t, x)
            k2 = f(n, t + h / 2, x + h / 2 * k1)
            k3 = f(n, t + h / 2, x + h / 2 * k2)
            k4 = f(n, t + h, x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            n += 1
        X.append(x)
        T.append(n * dt)
        TAU.append(control(n * dt, x)[0])
    return np.array(T), np.array(X), np.array(TAU)


# -- the cases ----------------------------------------------------------------------------------------
K_D_AD = np.array([[100.0, 5.0], [0.0, 80.0]])
LAM = np.array([[5.0, 0.0], [0.5, 4.0]])
GAMMA9 = np.diag(np.linspace(5.0, 15.0, 9))
GAMMA9[0, 3] = GAMMA9[3, 0] = 1.0                 # symmetric positive definite, not diagonal
THETA0 = np.linspace(0.1, 0.9, 9)
PULSES = (Pulse(0.0, 12.5, period=1.0, width=0.5, delay=0.0),          # switches at 0.5, 1.0, 1.5, 2.0
          Pulse(-2.0, -12.5, period=0.8, width=0.3, delay=0.25))      # 0.25, 0.55, 1.05, 1.35, 1.85
PID_FILTERED = {**TABLE_II, "qd1": PIDBlock(-2.0, -315.0, -0.05, 100.0)}   # a derivative on a velocity block
TRUE = ArmParameters(m2=3.1, lc2=0.3, I2=0.08, d1=0.4, d2=0.15)
ARM_X0 = (0.1, -0.2, 0.0, 0.3)


def _arm(params=TRUE, x0=ARM_X0, swap=None):
    return ArmPlant(params, tuple(x0[:2]), tuple(x0[2:])), NpArm(params, x0, swap)


CASE_NAMES = ("computed_torque", "computed_torque_saturated", "pd", "adaptive", "adaptive_friction",
              "adaptive_payload_at_1s", "mrac", "pid_model_reference", "hybrid", "linear_mrac", "pid_linear")


@lru_cache(maxsize=1)
def cases():
    """name -> (plant, controller, reference, sim kwargs, numpy plant, numpy law, numpy reference)."""
    pulses, np_pulses = PulseTrains(*PULSES), NpPulses(*PULSES)
    sin, np_sin = Sinusoid(), NpSinusoid()
    cases = {}

    K_P = np.array([[2000.0, 50.0], [-30.0, 1800.0]])
    K_D = np.array([[1000.0, 0.0], [20.0, 900.0]])
    cases["computed_torque"] = (*_arm(), ComputedTorque(K_P, K_D, ArmParameters()), sin, {},
                                NpComputedTorque(K_P, K_D, ArmParameters()), np_sin)
    cases["computed_torque_saturated"] = (*_arm(), ComputedTorque(K_P, K_D, ArmParameters()), sin,
                                          {"tau_max": (50.0, 20.0)}, NpComputedTorque(K_P, K_D, ArmParameters()),
                                          np_sin)
    K_P_pd = np.array([[100.0, 5.0], [0.0, 60.0]])
    cases["pd"] = (*_arm(), PD(K_P_pd, 20 * np.eye(2), True, ArmParameters(m2=2.0)),
                   Setpoint((0.5, -0.3)), {}, NpPD(K_P_pd, 20 * np.eye(2), ArmParameters(m2=2.0)),
                   NpSetpoint((0.5, -0.3)))

    ad = SlotineLi(K_D_AD, LAM, GAMMA9, THETA0)
    np_ad = NpSlotineLi(K_D_AD, LAM, GAMMA9)
    cases["adaptive"] = (*_arm(), ad, sin, {}, np_ad, np_sin)
    gamma11 = np.diag(np.linspace(5.0, 15.0, 11))
    cases["adaptive_friction"] = (*_arm(), SlotineLi(K_D_AD, LAM, gamma11, np.zeros(11), friction=True), sin, {},
                                  NpSlotineLi(K_D_AD, LAM, gamma11, friction=True), np_sin)
    grasp = TRUE.with_payload(2.0)
    plant, np_plant = _arm(swap=(1000, grasp))
    cases["adaptive_payload_at_1s"] = (plant, np_plant, ad, sin,
                                       {"events": (ParameterEvent(1.0, tuple(grasp.vector())),)}, np_ad, np_sin)

    cases["mrac"] = (*_arm(), ModelReference(ad), pulses, {}, NpModelReference(np_ad), np_pulses)
    cases["pid_model_reference"] = (*_arm(), ModelReference(PID(PID_FILTERED)), pulses, {},
                                    NpModelReference(NpPID(PID_FILTERED)), np_pulses)
    ref_model = ReferenceModel(6.0, 16.0, 2.0)
    cases["hybrid"] = (*_arm(), ModelReference(Sum((ad, PID(TABLE_II))), ref_model), pulses, {},
                       NpModelReference(NpSum(np_ad, NpPID(TABLE_II)), 6.0, 16.0, 2.0), np_pulses)

    lin_x0 = (0.1, -0.1, 0.0, 0.2)
    lin = LinearPlant(2.0, 20.0, 1.5, lin_x0[:2], lin_x0[2:])
    np_lin = NpLinear(2.0, 20.0, 1.5, lin_x0)
    Q = ((2.0, 0.5), (0.5, 1.0))
    cases["linear_mrac"] = (lin, np_lin, ModelReference(LinearMRAC(50.0, Q, 6.0, 16.0, (0.5, -0.2, 1.0)), ref_model),
                            pulses, {}, NpModelReference(NpLinearMRAC(50.0, Q, 6.0, 16.0), 6.0, 16.0, 2.0), np_pulses)
    cases["pid_linear"] = (lin, np_lin, ModelReference(PID(TABLE_II)), pulses, {},
                           NpModelReference(NpPID(TABLE_II)), np_pulses)
    assert tuple(cases) == CASE_NAMES
    return cases


def scaled_error(got, ref) -> float:
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    assert got.shape == ref.shape, f"shape {got.shape} != {ref.shape}"
    return float(np.abs(got - ref).max() / max(1.0, np.abs(ref).max())) if ref.size else 0.0


@pytest.fixture(scope="module", params=CASE_NAMES)
def case(request):
    plant, np_plant, controller, reference, kwargs, np_law, np_ref = cases()[request.param]
    run = simulate(plant, controller, reference, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT, **kwargs)
    t, X, tau = np_simulate(np_plant, np_law.law, np_ref, controller.initial_state(),
                            tau_max=kwargs.get("tau_max"))
    return request.param, plant, controller, reference, kwargs, run, (t, X, tau)


def test_compiled_simulation_equals_numpy_rk4(case):
    name, plant, controller, _, _, run, (t, X, tau) = case
    assert np.array_equal(run.t, t)
    nxp = plant.n_states
    errors = {"q": scaled_error(run.q, X[:, 0:2]), "qd": scaled_error(run.qd, X[:, 2:4]),
              "xc": scaled_error(run.xc, X[:, nxp:]), "tau": scaled_error(run.tau, tau)}
    assert max(errors.values()) < TOL, f"{name}: {errors}"
    assert run.xc.shape[1] == controller.n_states == len(run.xc_names)
    # the run is not trivial: it moves, and (for adaptive/MRAC) the states adapt
    assert np.abs(run.q).max() > 1e-2
    if run.xc.shape[1]:
        assert np.abs(run.xc[-1] - run.xc[0]).max() > 1e-3


def test_desired_signals_equal_the_numpy_reference(case):
    name, _, controller, _, _, run, (t, X, _) = case
    np_law = cases()[name][5]
    np_ref = cases()[name][6]
    for k, tk in enumerate(t[:: 20]):
        i = 20 * k
        ref = np_ref(tk)
        want = np_law.desired(X[i, 4:], ref) if isinstance(np_law, NpModelReference) else ref
        for key in ("q_d", "qd_d", "qdd_d"):
            assert scaled_error(run.desired[key][i], want[key]) < TOL, (name, key, tk)


def test_saturated_case_actually_saturates():
    _, _, _, _, _, run, _ = _run_named("computed_torque_saturated")
    assert np.all(np.abs(run.tau) <= np.array([50.0, 20.0]))
    assert np.isclose(np.abs(run.tau[:, 0]).max(), 50.0) and np.isclose(np.abs(run.tau[:, 1]).max(), 20.0)


def test_pulse_edges_fall_inside_the_horizon():
    """The pulse trains of the MRAC cases do switch inside (0, 2 s], so an edge evaluated on the
    wrong side by the compiled code would show in the comparison."""
    r1, r2 = PULSES
    assert [s for s in r1.switch_times(T_FINAL) if s > 0] == [0.5, 1.0, 1.5, 2.0]
    assert r2.switch_times(T_FINAL) == pytest.approx([0.25, 0.55, 1.05, 1.35, 1.85])
    for t in (0.0, 0.25, 0.3, 0.5, 0.55, 0.999, 1.0, 1.05, 1.35, 1.5):
        assert float(r1(t)) == np_pulse(r1, t) and float(r2(t)) == np_pulse(r2, t), t


def _run_named(name):
    plant, np_plant, controller, reference, kwargs, np_law, np_ref = cases()[name]
    run = simulate(plant, controller, reference, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT, **kwargs)
    return name, plant, controller, reference, kwargs, run, None


@pytest.mark.parametrize("name", CASE_NAMES)
def test_casadi_vm_equals_compiled(name):
    plant, _, controller, reference, kwargs, _, _ = cases()[name]
    fast = simulate(plant, controller, reference, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT, **kwargs)
    slow = simulate(plant, controller, reference, t_final=T_FINAL, dt=DT, output_dt=OUTPUT_DT, compiled=False,
                    **kwargs)
    for key in ("q", "qd", "xc", "tau", "p"):
        assert scaled_error(getattr(slow, key), getattr(fast, key)) < TOL, (name, key)


@pytest.mark.parametrize("t_final", [0.01, 0.1, 0.5, 1.0, 2.5])
def test_any_horizon_runs_compiled(t_final):
    """Horizons of 1, 10, 50, 100 and 250 samples.  The horizon sets the chunk length of the
    compiled mapaccum (min(500, samples)); the result must not depend on it, and the run must not
    fall back to the uncompiled path (a RuntimeWarning) while a compiler is there."""
    plant, np_plant, controller, reference, kwargs, np_law, np_ref = cases()["adaptive"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        run = simulate(plant, controller, reference, t_final=t_final)
    long = simulate(plant, controller, reference, t_final=3.0)
    n = len(run.t)
    assert n == round(t_final / OUTPUT_DT) + 1
    assert scaled_error(run.q, long.q[:n]) < TOL and scaled_error(run.xc, long.xc[:n]) < TOL
