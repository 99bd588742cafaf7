"""PID tuning (rrarm.stability.tuning, plant_models; docs/tuning.md), measured independently:

- the tuned open loop L(jw) = C(jw) G(jw) is evaluated with numpy on a dense grid from the gains
  and the plant's coefficients (eq. 27 written out here), not through python-control or the tuner;
- closed-loop poles are the roots of the characteristic polynomial built here by hand, and for
  the coupled arm the eigenvalues of a closed-loop matrix assembled here;
- the linearised arm is compared with central differences of robot.forward_dynamics and
  inverse_dynamics (other generated functions than the G the tuner differentiates);
- Table II is typed here from the paper, and its loop on eq. 25 computed on the grid.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rrarm.model.robot import Robot
from rrarm.stability.plant_models import JointPlant, linear_plant_joints, linearise_arm
from rrarm.stability.tuning import Target, TuningError, table_ii_loop, tune

# rad/s, 50 000 points per decade; shifted off the round targets (a grid point exactly at w_c
# would count one crossing twice)
W = np.logspace(-3, 5, 400_001) * 1.0000123

# Table II of the paper (on q - q_d and qd - qd_d): (Kp, Ki, Kd, N).
PAPER_TABLE_II = {1: ((-37.81, -78.28, -4.541, 974.0), (-2.00, -315.0, 0.0, 100.0)),
                  2: ((-32.93, -67.78, -3.955, 921.0), (-1.882, -98.42, 0.0, 100.0))}


def pid_jw(Kp, Ki, Kd, N, w):
    s = 1j * w
    return Kp + Ki / s + Kd * N * s / (s + N)


def crossings(L):
    """(frequencies where |L| crosses 1, PM there [deg]) by sign changes of log|L| on W, refined
    by linear interpolation in log w; (phase crossovers of -180 deg, |L| there)."""
    logmag = np.log(np.abs(L))
    k = np.nonzero(np.sign(logmag[:-1]) != np.sign(logmag[1:]))[0]
    t = logmag[k] / (logmag[k] - logmag[k + 1])
    wc = np.exp(np.log(W[k]) + t * (np.log(W[k + 1]) - np.log(W[k])))
    phase = np.degrees(np.unwrap(np.angle(L)))
    pm = 180.0 + (phase[k] + t * (phase[k + 1] - phase[k]))
    pm = (pm + 180.0) % 360.0 - 180.0
    im = L.imag
    j = np.nonzero((np.sign(im[:-1]) != np.sign(im[1:])) & (L.real[:-1] < 0))[0]
    return wc, pm, np.abs(L[j])


def char_poly_roots(pid, m, d, k):
    """Roots of s (s + N)(m s^2 + d s + k) + Kp s (s + N) + Ki (s + N) + Kd N s^2: the closed loop
    of eq. 27 on 1/(m s^2 + d s + k)."""
    Kp, Ki, Kd, N = pid
    den = np.polymul([1.0, N, 0.0], [m, d, k])
    num = np.polyadd(np.polyadd(Kp * np.array([1.0, N, 0.0]), Ki * np.array([0.0, 1.0, N])), [Kd * N, 0.0, 0.0])
    return np.roots(np.polyadd(den, num))


def gains(j):
    return (j.pid.Kp, j.pid.Ki, j.pid.Kd, j.pid.N)


CASES = [
    ("linear", None, 5.0, 60.0, 100.0),
    ("linear", None, 10.0, 45.0, 50.0),
    ("linear", None, 30.0, 70.0, 1000.0),
    ("rr", (0.3, 0.5), 10.0, 60.0, 100.0),      # both joints open-loop unstable (gravity)
    ("rr", (-1.2, 0.4), 8.0, 50.0, 100.0),      # near hanging: stable joints
    ("planar3", (0.1, -0.2, 0.3), 12.0, 60.0, 200.0),
    ("rp", (0.2, 0.3), 10.0, 55.0, 100.0),      # a prismatic joint
]


def plants_of(name, q0):
    if name == "linear":
        return linear_plant_joints(2), None
    lin = linearise_arm(Robot.load(name), q0)
    return lin.joints(), lin


@pytest.fixture(scope="module", params=CASES, ids=[f"{c[0]}-{c[2]:g}rad-{c[3]:g}deg" for c in CASES])
def tuned(request):
    name, q0, w, pm, N = request.param
    plants, lin = plants_of(name, q0)
    return tune(plants, Target(w, pm, N), name, lin), lin


def test_the_loop_crosses_once_at_the_bandwidth_with_the_phase_margin(tuned):
    tuning, _ = tuned
    t = tuning.target
    for j in tuning.joints:
        L = pid_jw(*gains(j), W) / (j.plant.m * (1j * W) ** 2 + j.plant.d * 1j * W + j.plant.k)
        wc, pm, _ = crossings(L)
        assert wc.size == 1, f"joint {j.joint}: |L| = 1 at {wc}"
        assert wc[0] == pytest.approx(t.bandwidth, rel=2e-5)
        assert pm[0] == pytest.approx(t.phase_margin, abs=1e-3)
        # the reported numbers are these
        assert j.loop.wgc == pytest.approx([t.bandwidth], rel=1e-6)
        assert j.loop.pm == pytest.approx([t.phase_margin], abs=1e-6)


def test_the_gain_margin_against_the_grid(tuned):
    """The smallest gain margin 1/|L| where the phase crosses -180 deg; a crossing through an
    undamped plant pole (|L| infinite: rr near hanging) is no margin and does not count."""
    tuning, _ = tuned
    for j in tuning.joints:
        L = pid_jw(*gains(j), W) / (j.plant.m * (1j * W) ** 2 + j.plant.d * 1j * W + j.plant.k)
        _, _, mags = crossings(L)
        mags = mags[mags < 1e6]
        if mags.size == 0:
            assert j.loop.gm == math.inf
        else:
            assert j.loop.gm == pytest.approx(1.0 / mags.max(), rel=1e-3)      # the smallest 1/|L|


def test_the_closed_loop_is_stable_and_its_poles_are_reported(tuned):
    tuning, _ = tuned
    for j in tuning.joints:
        roots = np.sort_complex(char_poly_roots(gains(j), j.plant.m, j.plant.d, j.plant.k))
        assert np.all(roots.real < 0), roots
        assert j.loop.stable
        np.testing.assert_allclose(np.sort_complex(j.loop.poles), roots, rtol=1e-6, atol=1e-8)


def test_the_gains_have_the_chosen_shape(tuned):
    """Ti = ti_td Td, Ki = Kp/Ti, Kd = Kp Td, N as given, all positive on r - y; the scenario's
    blocks are their negatives and the velocity blocks are off."""
    tuning, _ = tuned
    t = tuning.target
    blocks = tuning.scenario_gains()
    for j in tuning.joints:
        Kp, Ki, Kd, N = gains(j)
        assert min(Kp, Ki, Kd) > 0 and N == t.N
        assert (Kp / Ki) == pytest.approx(t.ti_td * Kd / Kp, rel=1e-12)
        assert blocks[f"q{j.joint}"] == {"Kp": -Kp, "Ki": -Ki, "Kd": -Kd, "N": N}
        assert blocks[f"qd{j.joint}"] == {"Kp": 0.0, "Ki": 0.0, "Kd": 0.0, "N": N}


def coupled_closed_loop(lin, pids):
    """Eigenvalues of the coupled linearised arm H dqdd + D dqd + K_G dq = tau under one PID per
    joint on e = r - dq (r = 0), state (dq, dqd, z, z_f):
    tau = Kp e + Ki z + Kd N (e - z_f),  z' = e,  z_f' = N (e - z_f)."""
    n = lin.n
    Kp, Ki, Kd, N = (np.array([p[i] for p in pids]) for i in range(4))
    # H, D, K_G are the linearisation's (checked against forward_dynamics below); the loop is
    # assembled here, not by python-control.
    Hinv = np.linalg.inv(lin.H)
    e = -np.eye(n)                                     # e = r - q with r = 0
    tau_q = np.diag(Kp + Kd * N) @ e                   # tau = Kp e + Ki z + Kd N (e - z_f)
    tau_z, tau_f = np.diag(Ki), np.diag(-Kd * N)
    Z = np.zeros((n, n))
    A = np.block([
        [Z, np.eye(n), Z, Z],
        [Hinv @ (tau_q - lin.K_G), -Hinv @ lin.D, Hinv @ tau_z, Hinv @ tau_f],
        [e, Z, Z, Z],
        [np.diag(N) @ e, Z, Z, -np.diag(N)],
    ])
    return np.linalg.eigvals(A)


def test_the_coupled_arm_closed_loop(tuned):
    tuning, lin = tuned
    if lin is None:
        assert tuning.coupled_poles is None
        return
    eig = np.sort_complex(coupled_closed_loop(lin, [gains(j) for j in tuning.joints]))
    np.testing.assert_allclose(np.sort_complex(tuning.coupled_poles), eig, rtol=1e-6, atol=1e-6)
    assert tuning.coupled_stable == bool(np.all(eig.real < 0))
    assert tuning.coupled_stable      # these targets are ones the coupled arms take


# -- the linearisation --------------------------------------------------------------------------
def fd_linearisation(robot, q0, h=1e-5):
    """(A, B, H) of xdot = f(x, tau) at (q0, 0, tau0) by central differences of forward_dynamics,
    with tau0 = inverse_dynamics(q0, 0, 0) and H's columns from inverse_dynamics (linear in qdd)."""
    n = robot.n
    q0 = np.asarray(q0, float)
    zero = np.zeros(n)
    tau0 = robot.inverse_dynamics(q0, zero, zero)

    def f(x, tau):
        return np.concatenate([x[n:], robot.forward_dynamics(x[:n], x[n:], tau)])

    x0 = np.concatenate([q0, zero])
    A = np.column_stack([(f(x0 + h * e, tau0) - f(x0 - h * e, tau0)) / (2 * h) for e in np.eye(2 * n)])
    B = np.column_stack([(f(x0, tau0 + h * e) - f(x0, tau0 - h * e)) / (2 * h) for e in np.eye(n)])
    H = np.column_stack([robot.inverse_dynamics(q0, zero, e) - tau0 for e in np.eye(n)])
    return A, B, H, tau0


@pytest.mark.parametrize("name", ["rr", "rr_standard", "planar3", "rp"])
def test_linearisation_matches_finite_differences_of_forward_dynamics(name):
    robot = Robot.load(name)
    rng = np.random.default_rng(7)
    for _ in range(3):
        q0 = rng.uniform(-1.5, 1.5, robot.n)
        lin = linearise_arm(robot, q0)
        A, B, H, tau0 = fd_linearisation(robot, q0)
        scale = max(1.0, np.abs(A).max())
        np.testing.assert_allclose(lin.A, A, atol=1e-6 * scale)
        np.testing.assert_allclose(lin.B, B, atol=1e-6 * max(1.0, np.abs(B).max()))
        np.testing.assert_allclose(lin.tau0, tau0, atol=1e-10 * max(1.0, np.abs(tau0).max()))
        n = robot.n
        K_G = -H @ A[n:, :n]                    # H dqdd = -K_G dq - D dqd + dtau
        for i, plant in enumerate(lin.joints()):
            assert plant.m == pytest.approx(H[i, i], rel=1e-9)
            assert plant.k == pytest.approx(K_G[i, i], rel=1e-5, abs=1e-5)


def test_linearisation_with_friction_and_a_broken_variant():
    robot = Robot.load("rr", d1=0.7, d2=0.3)
    q0 = np.array([0.4, -0.9])
    lin = linearise_arm(robot, q0)
    A, B, _, _ = fd_linearisation(robot, q0)
    np.testing.assert_allclose(lin.A, A, atol=1e-6 * np.abs(A).max())
    assert [p.d for p in lin.joints()] == [0.7, 0.3]
    # A sign slip in K_G would be seen by this comparison.
    broken = type(lin)(lin.robot, lin.q0, lin.H, lin.D, -lin.K_G, lin.tau0)
    assert not np.allclose(broken.A, A, atol=1e-3)


def test_linearisation_refuses_a_q0_of_the_wrong_size_or_nan():
    robot = Robot.load("rr")
    with pytest.raises(ValueError, match="q0 must have 2 entries"):
        linearise_arm(robot, [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="q0 must be finite"):
        linearise_arm(robot, [0.1, math.nan])


# -- Table II on the linear plant ---------------------------------------------------------------
def test_table_ii_matches_the_paper_as_typed_here():
    from rrarm.control.pid import TABLE_II
    for joint, (q, qd) in PAPER_TABLE_II.items():
        assert tuple(vars(TABLE_II[f"q{joint}"]).values()) == q
        assert tuple(vars(TABLE_II[f"qd{joint}"]).values()) == qd


@pytest.mark.parametrize("joint", [1, 2])
def test_table_ii_loop_on_eq_25_against_an_independent_computation(joint):
    q, qd = PAPER_TABLE_II[joint]
    s = 1j * W
    G = 1.0 / (s**2 + 3 * s + 25)
    # tau = C_q e + C_qd s e with e = q - q_d = -(r - y): on r - y the controller is -(C_q + s C_qd).
    L = -(pid_jw(*q, W) + s * pid_jw(*qd, W)) * G
    wc, pm, gm_mags = crossings(L)
    measured = table_ii_loop(JointPlant(1.0, 3.0, 25.0), joint)
    assert wc.size == 1 and measured.wgc == pytest.approx(list(wc), rel=1e-4)
    assert measured.pm == pytest.approx(list(pm), abs=1e-3)
    assert gm_mags.size == 0 and measured.gm == math.inf        # the phase never reaches -180 deg
    # poles: s (s + N)(s^2 + 3 s + 25) - [C_q numerator + (Kp_qd s + Ki_qd) s (s + N)] = 0
    Kp, Ki, Kd, N = q
    num_q = np.polyadd(np.polyadd(Kp * np.array([1.0, N, 0.0]), Ki * np.array([0.0, 1.0, N])), [Kd * N, 0.0, 0.0])
    num_qd = np.polymul([qd[0], qd[1]], [1.0, N, 0.0])
    char = np.polyadd(np.polymul([1.0, N, 0.0], [1.0, 3.0, 25.0]), -np.polyadd(num_q, num_qd))
    roots = np.sort_complex(np.roots(char))
    np.testing.assert_allclose(np.sort_complex(measured.poles), roots, rtol=1e-6)
    assert np.all(roots.real < 0) and measured.stable


# -- refusals -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, option", [
    ({"bandwidth": 0.0}, "bandwidth"), ({"bandwidth": -2.0}, "bandwidth"), ({"bandwidth": math.nan}, "bandwidth"),
    ({"phase_margin": 0.0}, "phase-margin"), ({"phase_margin": 90.0}, "phase-margin"),
    ({"phase_margin": -10.0}, "phase-margin"), ({"phase_margin": math.inf}, "phase-margin"),
    ({"N": 0.0}, "N"), ({"N": -1.0}, "N"), ({"N": math.nan}, "N"), ({"ti_td": 0.0}, "ti-td"),
])
def test_targets_out_of_range_are_refused(kwargs, option):
    args = {"bandwidth": 10.0, "phase_margin": 60.0, "N": 100.0, **kwargs}
    with pytest.raises(TuningError) as info:
        Target(**args)
    assert info.value.option == option and str(info.value).startswith(f"--{option}: ")


def test_a_phase_no_pid_can_give_is_refused():
    """Below eq. 25's resonance G has ~0 deg, so PM = 60 needs -120 deg from the PID, which a PID
    with positive gains (-90..90 deg) cannot give."""
    with pytest.raises(TuningError, match="unreachable for joint 1.*between -90 and"):
        tune(linear_plant_joints(2), Target(1.0, 60.0, 100.0))
    # and above: the plant's -180 deg plus the filter's lag leave less than 80 deg of lead at N = 100
    with pytest.raises(TuningError, match="unreachable"):
        tune(linear_plant_joints(2), Target(200.0, 80.0, 100.0))


def test_a_second_crossover_is_refused():
    """rr at q0 = (0.3, 0.5): joint 2 is unstable (pole at ~4.6 rad/s); a crossover at 5 rad/s
    makes |L| cross 1 three times."""
    plants, _ = plants_of("rr", (0.3, 0.5))
    with pytest.raises(TuningError, match="also crosses .* unstable pole"):
        tune(plants, Target(5.0, 60.0, 100.0))
