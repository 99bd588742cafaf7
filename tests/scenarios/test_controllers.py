"""Closed-loop behaviour of the paper's controllers, checked against what the theory says.

Every claim here is measured on a simulated run (fixed-step RK4, dt = 1e-3 s, one sample every
10 ms unless said otherwise) and compared with a number derived independently: the closed-form
error of computed torque, the Lyapunov function of the adaptive law, the base parameters of the
true arm, python-control's transfer functions for the linear plant.
"""
from __future__ import annotations

import casadi as ca
import control
import numpy as np
import pytest

import rrarm
from rrarm import ArmParameters, RRArm
from rrarm.model.base_parameters import base_of
from rrarm.control import PID, TABLE_II, ComputedTorque, ModelReference, SlotineLi
from rrarm.sim.plants import ArmPlant, LinearPlant
from rrarm.sim.references import Setpoint, Sinusoid
from rrarm.sim.simulate import ParameterEvent, SimulationDiverged, simulate

I2, I9 = np.eye(2), np.eye(9)
K_P_CT, K_D_CT = 2000.0, 1000.0


def adaptive(K_D=100.0, lam=5.0, Gamma=10.0):
    """SlotineLi with scalar gains (K_D I, lam I, Gamma I), theta_hat(0) = 0."""
    return SlotineLi(K_D=K_D * I2, lam=lam * I2, Gamma=Gamma * I9, theta_hat0=np.zeros(9))


def window(result, t0, t1=np.inf):
    return (result.t >= t0 - 1e-9) & (result.t <= t1 + 1e-9)


# -- computed torque (paper VI.B, Fig. 2) ---------------------------------------------------------
@pytest.fixture(scope="module")
def ct_exact():
    return simulate(ArmPlant(), ComputedTorque(K_P_CT * I2, K_D_CT * I2), Sinusoid(), t_final=10.0)


def test_computed_torque_error_is_the_closed_form_of_the_linear_error_dynamics(ct_exact):
    """With the exact model, e'' + K_D e' + K_P e = 0 per joint: poles p = (-K_D +- sqrt(K_D^2 -
    4 K_P)) / 2 = -2.004 and -997.996.  The arm starts at rest on q_d(0) = 0 but qd_d(0) = A w, so
    e(0) = 0, e'(0) = -A w and e(t) = e'(0) (exp(p1 t) - exp(p2 t)) / (p1 - p2)."""
    disc = np.sqrt(K_D_CT**2 - 4 * K_P_CT)
    p1, p2 = (-K_D_CT + disc) / 2, (-K_D_CT - disc) / 2
    assert p1 == pytest.approx(-2.004, abs=1e-3) and p2 == pytest.approx(-997.996, abs=1e-3)
    ed0 = -np.array([0.4 * 0.4 * np.pi, -0.5 * 0.5 * np.pi])
    t = ct_exact.t[:, None]
    e_exact = ed0 * (np.exp(p1 * t) - np.exp(p2 * t)) / (p1 - p2)
    # Peak |e| is |e'(0)| / (p1 - p2) ~ 7.9e-4 rad (joint 2).  The only discrepancy is RK4 on the
    # fast pole (h p2 ~ -1, first few steps): measured 7.7e-9; 1e-7 is 1e-4 of the peak.
    assert np.abs(ct_exact.e - e_exact).max() < 1e-7
    assert np.abs(ct_exact.e).max(axis=0) == pytest.approx(np.abs(e_exact).max(axis=0), rel=1e-3)


def test_computed_torque_error_decays_below_1e_6_after_5_s(ct_exact):
    """exp(p1 * 5 s) = 4.4e-5 times the 7.9e-4 peak gives 3.5e-8 rad; 1e-6 leaves a margin of 30
    and is still 500 times below the peak (7.7e-4)."""
    late = np.abs(ct_exact.e[window(ct_exact, 5.0)]).max()
    assert late < 1e-6
    assert np.abs(ct_exact.e).max() > 500 * 1e-6


def test_computed_torque_with_a_wrong_model_tracks_much_worse(ct_exact):
    """True m2 = 4.0 kg, believed 2.5 kg: the error no longer obeys the linear dynamics and stays
    at the size of the model error (measured: 6.3e-3 rad vs 3.5e-8 rad with the exact model)."""
    wrong = simulate(ArmPlant(ArmParameters(m2=4.0)), ComputedTorque(K_P_CT * I2, K_D_CT * I2), Sinusoid(),
                     t_final=10.0)
    exact_late = np.abs(ct_exact.e[window(ct_exact, 5.0)]).max()
    wrong_late = np.abs(wrong.e[window(wrong, 5.0)]).max()
    assert wrong_late > 1e-3
    assert wrong_late > 1e4 * exact_late


# -- adaptive (Slotine-Li, eqs. 6-7 corrected) -----------------------------------------------------
@pytest.fixture(scope="module")
def adaptive_run():
    return simulate(ArmPlant(), adaptive(), Sinusoid(), t_final=400.0)


# RK4 with dt = 1e-3 conserves the exact balance Vdot = -s^T K_D s to far better than this: V was
# measured to fall at every one of the 40 000 samples (largest increment -5e-15).  The tolerance
# only absorbs round-off of V itself (~1e-15 relative); a broken law raises V by 1e-2..1e-1
# relative per sample, seven orders of magnitude above it.
V_TOL = 1e-9


def test_adaptive_lyapunov_function_never_increases(adaptive_run, V, arm):
    v = V(adaptive_run, arm, arm.theta, lam=5.0, Gamma=10.0, theta_slice=slice(0, 9))
    dv = np.diff(v)
    assert np.all(dv <= V_TOL * v[:-1]), f"V rises by {np.max(dv / v[:-1]):.3g} relative at t = " \
                                         f"{adaptive_run.t[1 + np.argmax(dv / v[:-1])]:.3f} s"
    # and it does decrease: most of V(0) (s(0) from qd_d(0) plus |theta|^2 / Gamma) is dissipated.
    assert v[-1] < 0.2 * v[0]


@pytest.mark.parametrize("broken, why", [
    (dict(Gamma=-10.0), "adaptive law with the wrong sign"),
    (dict(lam=-5.0), "the paper's printed s = edot - lambda e"),
], ids=["Gamma_negative", "lam_negative"])
def test_broken_adaptive_law_fails_the_lyapunov_check(broken, why, V, arm):
    """The same check on a broken law: V (of the CORRECT law: lam = 5, Gamma = 10 I) rises before
    the run blows up.  If the run diverges, the check is repeated on the horizon just before."""
    controller = adaptive(**broken)
    try:
        run = simulate(ArmPlant(), controller, Sinusoid(), t_final=5.0)
    except SimulationDiverged as exc:
        t_ok = round(exc.time - 0.01, 2)
        assert t_ok >= 0.05, f"{why}: diverged at once ({exc}), too early to look at V"
        # chunks of 7 samples: any chunk length gives the same run (see test_reference_stepper), and
        # this one sidesteps the horizons of exactly 10 or 100 samples reported there.
        run = simulate(ArmPlant(), controller, Sinusoid(), t_final=t_ok, samples_per_chunk=7)
    v = V(run, arm, arm.theta, lam=5.0, Gamma=10.0, theta_slice=slice(0, 9))
    rel = np.diff(v) / v[:-1]
    assert rel.max() > 1e3 * V_TOL, f"{why}: V did not rise (max relative increment {rel.max():.3g})"


def test_adaptive_estimates_stay_inside_the_lyapunov_bound(adaptive_run, V, arm):
    """V(t) <= V(0) bounds |theta_tilde| <= sqrt(2 Gamma V(0)) and s^T H s <= 2 V(0) for all t."""
    v0 = V(adaptive_run, arm, arm.theta, lam=5.0, Gamma=10.0, theta_slice=slice(0, 9))[0]
    theta_tilde = adaptive_run.xc[:, :9] - arm.theta
    assert np.all(np.isfinite(adaptive_run.xc))
    assert np.linalg.norm(theta_tilde, axis=1).max() <= np.sqrt(2 * 10.0 * v0)
    s = adaptive_run.edot + 5.0 * adaptive_run.e
    H = arm.H_batch(adaptive_run.q)
    assert np.einsum("ni,nij,nj->n", s, H, s).max() <= 2 * v0 * (1 + 1e-9)


def test_adaptive_base_parameters_converge_to_the_true_ones(adaptive_run, arm):
    """Eq. 23 is persistently exciting for the 5 base combinations.  Measured after 400 s:
    relative errors 2.3e-4, 1.3e-3, 1.0e-3, 1.2e-6, 1.4e-6 (theta3+theta6 = m2 lc2^2 + I2 = 0.21 is
    the slowest); 2.1e-5 for the vector.  The estimate also improves from 200 s to 400 s."""
    b_true = arm.theta_b
    b_end = base_of(adaptive_run.xc[-1, :9])
    rel = np.abs(b_end - b_true) / np.abs(b_true)
    assert np.linalg.norm(b_end - b_true) / np.linalg.norm(b_true) < 1e-3
    assert rel.max() < 5e-3, f"base parameter relative errors {rel}"
    b_mid = base_of(adaptive_run.xc[adaptive_run.t.searchsorted(200.0), :9])
    assert np.linalg.norm(b_end - b_true) < 0.5 * np.linalg.norm(b_mid - b_true)
    # tracking has converged too
    assert np.abs(adaptive_run.e[window(adaptive_run, 300.0)]).max() < 1e-4


def test_adaptive_raw_parameters_are_not_identified(adaptive_run, arm):
    """theta1, theta2, theta5 multiply the same column of Y (they only appear as theta1+theta2+
    theta5), as do theta3, theta6 and theta7, theta8.  With Gamma = 10 I and theta_hat(0) = 0 their
    estimates stay equal, so each converges to the mean of the true values, not to its own:
    theta_hat5 -> (2.5 + 2.5 + 0.833) / 3 = 1.944 while theta5 = I1 = 0.833."""
    th = adaptive_run.xc[:, :9]
    theta = arm.theta
    for group in ((0, 1, 4), (2, 5), (6, 7)):
        for k in group[1:]:
            assert np.abs(th[:, k] - th[:, group[0]]).max() <= 1e-12 * np.abs(th).max()
        assert th[-1, group[0]] == pytest.approx(np.mean(theta[list(group)]), rel=5e-3)
    assert abs(th[-1, 4] / theta[4] - 1) > 1.0          # theta_hat5 is more than 100 % off
    assert abs(th[-1, 0] / theta[0] - 1) > 0.2          # theta_hat1 ~ 22 % off
    assert abs(th[-1, 6] / theta[6] - 1) > 0.2          # theta_hat7 ~ 25 % off


# -- MRAC on the arm (ModelReference + SlotineLi, paper VI.C) ---------------------------------------
def test_mrac_lyapunov_function_never_increases_off_the_switches(paths, V, arm):
    """With q_d, qd_d, qdd_d of the reference model (result.desired), V of the inner adaptive law
    still obeys Vdot = -s^T K_D s.  The pulse command r jumps at the switch times, which lie on
    step boundaries: the last RK4 stage of the step ending at a switch already sees the new level,
    a first-order local error that raised V by up to 6e-8 relative (measured) in that one sample.
    So: off the switch samples the strict V_TOL, on them 1e-6."""
    scenario = rrarm.load_scenario(paths.scenarios / "mrac.yaml")
    reference = scenario.reference.build()
    run = simulate(ArmPlant(), ModelReference(adaptive()), reference, t_final=400.0)
    assert np.array_equal(run.desired["q_d"], run.xc[:, 0:2])
    assert run.xc_names[4:13] == [f"theta_hat{i}" for i in range(1, 10)]
    v = V(run, arm, arm.theta, lam=5.0, Gamma=10.0, theta_slice=slice(4, 13))
    rel = np.diff(v) / v[:-1]
    switches = sorted(reference.r1.switch_times(400.0) + reference.r2.switch_times(400.0))
    at_switch = np.zeros(len(rel), bool)
    for ts in switches:
        k = int(np.searchsorted(run.t, ts - 1e-9))     # the sample interval (t_k-1, t_k] holding ts
        if 1 <= k <= len(rel):
            at_switch[k - 1] = True
    assert at_switch.sum() >= 15
    assert rel[~at_switch].max() <= V_TOL, f"V rises off a switch at t = {run.t[1:][~at_switch][np.argmax(rel[~at_switch])]}"
    assert rel[at_switch].max() <= 1e-6
    assert v[-1] < 0.2 * v[0]


# -- payload grasped mid-run (paper I) -------------------------------------------------------------
@pytest.fixture(scope="module")
def payload_runs():
    grasp = ParameterEvent(200.0, tuple(RRArm().with_payload(2.0).p), "payload 2 kg")
    runs = {}
    for label, controller in (("adaptive", adaptive()), ("ct", ComputedTorque(K_P_CT * I2, K_D_CT * I2))):
        runs[label] = simulate(ArmPlant(), controller, Sinusoid(), t_final=400.0, events=(grasp,))
    return runs


def test_payload_event_changes_the_plant_at_200_s(payload_runs):
    run = payload_runs["adaptive"]
    new = RRArm().with_payload(2.0).p
    before, after = run.t < 200.0 - 1e-9, run.t >= 200.0 - 1e-9
    assert np.all(run.p[before] == RRArm().p) and np.all(run.p[after] == new)
    assert new[1] == 4.5      # m2 + 2 kg


def test_adaptive_reconverges_after_the_grasp(payload_runs):
    """Adaptive: max |e| in 350..400 s was measured 6.3e-5 rad (bound 5e-4); the base parameters
    converge to the NEW arm's theta_b (vector relative error measured 2.9e-4; per entry at most
    7.5e-3) and are far from the old arm's."""
    run = payload_runs["adaptive"]
    assert np.abs(run.e[window(run, 350.0)]).max() < 5e-4
    b_new, b_old = RRArm().with_payload(2.0).theta_b, RRArm().theta_b
    b_hat = base_of(run.xc[-1, :9])
    assert np.linalg.norm(b_hat - b_new) / np.linalg.norm(b_new) < 1e-3
    assert (np.abs(b_hat - b_new) / np.abs(b_new)).max() < 2e-2
    assert np.linalg.norm(b_hat - b_old) / np.linalg.norm(b_old) > 0.1


def test_computed_torque_with_the_stale_model_tracks_worse_after_the_grasp(payload_runs):
    """Computed torque keeps believing m2 = 2.5 kg: exact before the grasp (measured 5e-11 rad in
    150..200 s), 2.9e-2 rad in 350..400 s, 450 times the adaptive controller's error."""
    ct_run, ad_run = payload_runs["ct"], payload_runs["adaptive"]
    assert np.abs(ct_run.e[window(ct_run, 150.0, 199.99)]).max() < 1e-8
    ct_late = np.abs(ct_run.e[window(ct_run, 350.0)]).max()
    ad_late = np.abs(ad_run.e[window(ad_run, 350.0)]).max()
    assert ct_late > 1e-2
    assert ct_late / ad_late > 100


# -- PID (Table II, eq. 27) on the linear plant of eq. 25 ---------------------------------------------
S = control.tf("s")
G_P = 1 / (S**2 + 3 * S + 25)           # eq. 25
W_M = 1 / (S**2 + 8 * S + 25)           # eq. 24


def pid_tf(block):
    """Kp + Ki/s + Kd N s / (s + N), eq. 27."""
    return block.Kp + block.Ki / S + block.Kd * block.N * S / (S + block.N)


def closed_loop_tf(j: int):
    """y_j / y_dj.  The controller acts on e = y - y_d and edot = s e: u = K(s) e with
    K = PID_qj + s PID_qdj, so the loop is y = G_p K (y - y_d): T = feedback(-K G_p, 1)."""
    K = pid_tf(TABLE_II[f"q{j}"]) + S * pid_tf(TABLE_II[f"qd{j}"])
    return control.minreal(control.feedback(-K * G_P, 1), verbose=False)


def step_of(sys, t):
    """Exact unit-step response of a (diagonalisable) SISO state-space system at the times t."""
    A, B, C, D = (np.asarray(m, float) for m in control.ssdata(sys))
    lam, Vec = np.linalg.eig(A)
    w, c = np.linalg.solve(Vec, B[:, 0]), C[0] @ Vec
    return np.real((np.expm1(np.outer(t, lam)) / lam) @ (c * w)) + D[0, 0]


@pytest.mark.parametrize("j", [1, 2])
def test_pid_on_linear_plant_is_stable_with_unit_dc_gain(j):
    T = closed_loop_tf(j)
    assert np.all(np.real(T.poles()) < -0.1), T.poles()
    assert control.dcgain(T) == pytest.approx(1.0, abs=1e-9)   # integral action: no steady error


@pytest.fixture(scope="module")
def pid_linear_run(paths):
    scenario = rrarm.load_scenario(paths.scenarios / "compare_linear.yaml")
    reference = scenario.reference.build()
    return reference, simulate(LinearPlant(), ModelReference(PID(TABLE_II)), reference, t_final=149.0)


@pytest.mark.parametrize("j", [1, 2])
def test_pid_on_linear_plant_matches_python_control(pid_linear_run, j):
    """y_j = T_j W_m r_j: superpose exact step responses of T_j W_m at the switches of r_j.  The
    simulated switch is seen by the last RK4 stage of the step ending on it, i.e. it acts dt/6
    early; against the exact switch time the difference is O(dt |dr| max|impulse|) (measured
    2.2e-4), against the switch at t_k - dt/6 it is 1.4e-7.  One of the two must hold to 1e-6."""
    reference, run = pid_linear_run
    pulse = reference.r1 if j == 1 else reference.r2
    sys = control.ss(control.minreal(closed_loop_tf(j) * W_M, verbose=False))
    switches = pulse.switch_times(run.t[-1])
    levels = [float(pulse(t)) for t in switches]
    before = [pulse.low] + levels[:-1]
    diffs = []
    for shift in (0.0, 1e-3 / 6):
        y = np.zeros_like(run.t)
        for ts, new, old in zip(switches, levels, before):
            t0 = ts - (shift if ts > 0 else 0.0)
            m = run.t >= t0
            y[m] += (new - old) * step_of(sys, run.t[m] - t0)
        diffs.append(np.abs(y - run.q[:, j - 1]).max())
    assert max(diffs) < 1e-3, diffs
    assert min(diffs) < 1e-6, diffs


def test_pid_on_linear_plant_error_bounded_and_settles_after_the_last_switch(pid_linear_run):
    """Last switches: r1 at 100 s, r2 at 110 s.  The slowest closed-loop poles are -0.21 and
    -0.44, so 35 s later the error is down by exp(-7) at least."""
    _, run = pid_linear_run
    e = np.abs(run.e)
    assert np.all(np.isfinite(e)) and e.max() < 0.5
    assert e[window(run, 140.0)].max() < 1e-3
    assert e[window(run, 140.0)].max() < 0.01 * e[window(run, 110.0, 112.0)].max()


class ConstantTorque:
    """A dummy controller (the Controller protocol) whose law returns a constant input."""

    name = "constant"
    n_states = 0

    def __init__(self, u):
        self.u = tuple(u)

    def initial_state(self):
        return np.zeros(0)

    def state_names(self):
        return []

    def law(self, t, q, qd, xc, ref):
        return ca.DM(self.u) + 0 * t, ca.DM.zeros(0, 1)

    def desired(self, t, xc, ref):
        return {k: ref[k] for k in ("q_d", "qd_d", "qdd_d")}


def test_linear_plant_step_response_equals_python_control():
    """LinearPlant driven open loop by u = (1, 2): y_j = u_j * step response of G_p (eq. 25)."""
    u = (1.0, 2.0)
    run = simulate(LinearPlant(), ConstantTorque(u), Setpoint(), t_final=5.0)
    ref = control.step_response(G_P, T=run.t)
    for j in range(2):
        assert np.abs(run.q[:, j] - u[j] * ref.outputs).max() < 1e-6
    assert np.all(run.tau == np.array(u))
    # and the final value approaches the DC gain 1/25
    assert run.q[-1, 0] == pytest.approx(1 / 25, rel=1e-2)


# -- torque saturation ------------------------------------------------------------------------------
def test_torque_saturation_bounds_the_applied_torque():
    """Computed torque demands H (-K_D edot(0)) ~ hundreds of N m at t = 0.  With tau_max =
    (50, 20) the applied torque never exceeds it, it does reach it, and the motion differs."""
    tau_max = (50.0, 20.0)
    free = simulate(ArmPlant(), ComputedTorque(K_P_CT * I2, K_D_CT * I2), Sinusoid(), t_final=2.0)
    sat = simulate(ArmPlant(), ComputedTorque(K_P_CT * I2, K_D_CT * I2), Sinusoid(), t_final=2.0,
                   tau_max=tau_max)
    assert np.all(np.abs(free.tau).max(axis=0) > np.array(tau_max)), "saturation would not be active"
    assert np.all(np.abs(sat.tau) <= np.array(tau_max))
    assert np.any(np.abs(sat.tau[:, 0]) == tau_max[0]) or np.any(np.abs(sat.tau[:, 1]) == tau_max[1])
    assert np.abs(sat.q - free.q).max() > 1e-6
    # a scalar tau_max applies to both joints
    sat1 = simulate(ArmPlant(), ComputedTorque(K_P_CT * I2, K_D_CT * I2), Sinusoid(), t_final=2.0, tau_max=30.0)
    assert np.all(np.abs(sat1.tau) <= 30.0)
