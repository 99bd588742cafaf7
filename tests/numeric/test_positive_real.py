"""PR / SPR test (rrarm.stability) and the linear systems of paper VI.C / VII (rrarm.stability.linear).

Every expected number below comes from a closed form written next to it, not from a run.
"""

import dataclasses
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest

from rrarm.stability.linear import (
    TABLE_II,
    A_m,
    JointPID,
    PIDGains,
    hybrid_error_model,
    linear_plant,
    lyapunov_P,
    mrac_error_block,
    reference_model,
)
from rrarm.stability import PositiveRealResult, as_abcd, positive_real

s = control.tf("s")


def tf(num, den):
    return control.tf(num, den)


def mimo(entries):
    """2x2 TransferFunction from a nested list of (num, den)."""
    return control.tf([[e[0] for e in row] for row in entries],
                      [[e[1] for e in row] for row in entries])


# --- SISO cases with closed-form answers ------------------------------------------------------


def test_first_order_lag_is_spr():
    # Phi(w) = 2 / (1 + w^2) > 0, -> 0 at w = oo; w^2 Phi -> 2 (= -2 CAB, C = B = 1, A = -1).
    r = positive_real(tf([1], [1, 1]))
    assert r.is_pr and r.is_spr and r.agree and r.hurwitz
    assert r.margin == pytest.approx(0.0, abs=1e-12) and r.w_min == np.inf
    assert r.limit == pytest.approx(2.0)
    assert r.crossings == ()


def test_second_order_lag_is_not_pr():
    # Phi = 2 (1 - w^2) / ((1 - w^2)^2 + w^2); with u = w^2, dPhi/du = 0 at u = 2:
    # min Phi = -2/3 at w = sqrt(2); Phi = 0 at w = 1.
    r = positive_real(tf([1], [1, 1, 1]))
    assert not r.is_pr and not r.is_spr and r.agree
    assert r.margin == pytest.approx(-2.0 / 3.0, rel=1e-9)
    assert r.w_min == pytest.approx(np.sqrt(2.0), rel=1e-5)
    assert r.crossings == pytest.approx((1.0,), rel=1e-8)
    assert "indefinite" in r.reason


def test_biproper_lead_is_spr():
    # Phi = 2 (2 + w^2) / (1 + w^2): from 4 at w = 0 down to 2 = D + D^T at w = oo.
    r = positive_real(tf([1, 2], [1, 1]))
    assert r.is_pr and r.is_spr and r.agree
    assert r.margin == pytest.approx(2.0) and r.w_min == np.inf
    assert r.feedthrough == pytest.approx(2.0) and r.limit is None


def test_integrator_is_pr_not_spr():
    # 1/s: simple pole at 0 with residue 1 >= 0, Phi = 0 everywhere; A = 0 is not Hurwitz.
    r = positive_real(tf([1], [1, 0]))
    assert r.is_pr and not r.is_spr and not r.hurwitz and r.agree
    assert r.margin == pytest.approx(0.0, abs=1e-12)
    assert "imaginary axis" in r.reason


def test_positive_re_but_relative_degree_two_at_infinity_is_not_spr():
    # (s + 3)/((s + 1)(s + 2)): Re Z(jw) = 6 / |den|^2 > 0 at every w, but CAB = 0 so
    # w^2 Re Z -> 0 and Z(s - eps) is not PR for any eps > 0: only condition (iii) catches it.
    Z = tf([1, 3], [1, 3, 2])
    w = np.logspace(-2, 3, 50)
    assert np.all(np.real(Z(1j * w)) > 0)
    r = positive_real(Z)
    assert r.is_pr and not r.is_spr and r.agree
    assert r.limit == pytest.approx(0.0, abs=1e-9)
    assert "lim w^2" in r.reason


@pytest.mark.parametrize(
    "Z, is_pr, words",
    [
        (tf([1, 0], [1, 0, 1]), True, "imaginary axis"),        # s/(s^2+1): residues 1/2, 1/2
        (tf([-1, 0], [1, 0, 1]), False, "not positive semidefinite"),  # residues -1/2
        (tf([1], [1, 0, 1]), False, "not Hermitian"),           # residue 1/(2j) at s = j
        (tf([1, 1], [1, 2, 0]), True, "imaginary axis"),        # (s+1)/(s(s+2)): residue 1/2 at 0
        (tf([1], [1, -1]), False, "right half plane"),          # 1/(s-1)
    ],
)
def test_imaginary_axis_and_unstable_poles(Z, is_pr, words):
    r = positive_real(Z)
    assert r.is_pr is is_pr and not r.is_spr
    assert words in r.reason


def test_non_hermitian_residue_makes_margin_minus_infinity():
    # 1/(s^2 + 1) = (1/(2j)) / (s - j) + ...: Phi = 2 / (1 - w^2), unbounded below at w -> 1+.
    r = positive_real(tf([1], [1, 0, 1]))
    assert r.margin == -np.inf and r.w_min == pytest.approx(1.0)


# --- MIMO -------------------------------------------------------------------------------------


def test_diagonal_of_spr_entries_is_spr():
    # diag(1/(s+1), (s+2)/(s+3)): D + D^T = diag(0, 2) is singular but not zero, so condition
    # (iii) runs on ker(D + D^T) = e1: L = 2 from the 1/(s+1) entry.
    Z = mimo([[([1], [1, 1]), ([0], [1])], [([0], [1]), ([1, 2], [1, 3])]])
    r = positive_real(Z)
    assert r.is_pr and r.is_spr and r.agree
    assert r.feedthrough == pytest.approx(0.0, abs=1e-12)
    assert r.limit == pytest.approx(2.0)


@pytest.mark.parametrize("k, is_spr, margin", [(1.0, True, 0.0), (3.0, False, -2.0)])
def test_symmetric_coupling(k, is_spr, margin):
    # Z = M / (s + 1), M = [[2, k], [k, 2]]: Phi = 2 M / (1 + w^2), eigenvalues of M are 2 -+ k.
    # k = 1: SPR. k = 3: Phi(0) has eigenvalue 2 (2 - 3) = -2, the most negative value.
    Z = mimo([[([2], [1, 1]), ([k], [1, 1])], [([k], [1, 1]), ([2], [1, 1])]])
    r = positive_real(Z)
    assert r.is_spr is is_spr and r.is_pr is is_spr and r.agree
    assert r.margin == pytest.approx(margin, abs=1e-9)
    if not is_spr:
        assert r.w_min == pytest.approx(0.0, abs=1e-9)


def test_non_symmetric_coupling_breaks_positivity_at_high_frequency():
    # Z = [[1, k], [0, 1]] / (s + 1): lambda_min Phi = (2 - k sqrt(1 + w^2)) / (1 + w^2), with
    # v = sqrt(1 + w^2) minimal at v = 4/k: for k = 1/2, -1/32 at w = sqrt(63); Phi is singular
    # at w = sqrt(15). CB is not symmetric, so w^2 Phi diverges (limit -inf).
    Z = mimo([[([1], [1, 1]), ([0.5], [1, 1])], [([0], [1]), ([1], [1, 1])]])
    r = positive_real(Z)
    assert not r.is_pr and r.agree
    assert r.margin == pytest.approx(-1.0 / 32.0, rel=1e-9)
    assert r.w_min == pytest.approx(np.sqrt(63.0), rel=1e-5)
    assert r.crossings == pytest.approx((np.sqrt(15.0),), rel=1e-8)
    assert r.limit == -np.inf


def test_rank_deficient_z_is_pr_not_spr():
    # Z = [[1, 1], [1, 1]] / (s + 1): Phi >= 0 but det Phi = 0 at every w.
    Z = mimo([[([1], [1, 1]), ([1], [1, 1])], [([1], [1, 1]), ([1], [1, 1])]])
    r = positive_real(Z)
    assert r.is_pr and not r.is_spr
    assert "every w" in r.reason


# --- the two tests check each other -----------------------------------------------------------


def test_hamiltonian_finds_a_narrow_dip_that_a_coarse_sweep_misses():
    # Z = 1 + 1/(s + 0.3) + c s / (s^2 + 2 zeta w0 s + w0^2): the resonance adds
    # 2 c / (2 zeta w0) to Phi at w0 over a band ~ zeta w0 = 1.2e-6 rad/s wide.
    zeta, w0 = 1e-6, 1.2345
    c = -4 * zeta * w0
    Z = 1 + tf([1], [1, 0.3]) + tf([c, 0], [1, 2 * zeta * w0, w0**2])
    phi_w0 = 2 + 2 * 0.3 / (0.09 + w0**2) + c / (zeta * w0)
    r = positive_real(Z, points_per_decade=10)
    assert not r.kyp_pr and r.sweep_pr and not r.agree
    assert not r.is_pr and "disagree" in r.reason
    assert r.margin == pytest.approx(phi_w0, rel=1e-6)
    assert r.w_min == pytest.approx(w0, rel=1e-6)


# --- input forms and errors -------------------------------------------------------------------


CASES = [
    tf([1], [1, 1]),
    tf([1], [1, 1, 1]),
    tf([1, 2], [1, 1]),
    tf([1], [1, 0]),
    tf([1, 3], [1, 3, 2]),
    mimo([[([1], [1, 1]), ([0.5], [1, 1])], [([0], [1]), ([1], [1, 1])]]),
    mimo([[([2], [1, 1]), ([1], [1, 1])], [([1], [1, 1]), ([2], [1, 1])]]),
]


@pytest.mark.parametrize("Z", CASES)
def test_tuple_statespace_and_tf_give_the_same_verdict(Z):
    abcd = as_abcd(Z)
    results = [positive_real(Z), positive_real(control.ss(*abcd)), positive_real(abcd)]
    if Z.issiso():
        results.append(positive_real(control.tf2ss(Z)))  # python-control's own realization
    first = results[0]
    for r in results[1:]:
        assert (r.is_pr, r.is_spr) == (first.is_pr, first.is_spr)
        assert r.margin == pytest.approx(first.margin, rel=1e-6, abs=1e-12)


def test_improper_raises():
    with pytest.raises(ValueError, match="improper.*numerator degree 2 > denominator degree 1"):
        positive_real(tf([1, 2, 3], [1, 1]))


def test_non_square_raises():
    with pytest.raises(ValueError, match="square.*2 outputs and 1 input"):
        positive_real(control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]]))
    with pytest.raises(ValueError, match="square.*1 outputs and 2 inputs"):
        positive_real(control.ss([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]]))
    with pytest.raises(ValueError, match="square"):
        positive_real(([[-1.0]], [[1.0]], [[1.0], [2.0]], [[0.0], [0.0]]))


def test_other_bad_inputs():
    with pytest.raises(ValueError, match="inconsistent shapes"):
        positive_real(([[-1.0]], [[1.0], [1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="NaN"):
        positive_real(([[np.nan]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="continuous-time"):
        positive_real(control.tf([1], [1, -0.5], dt=0.1))
    with pytest.raises(TypeError):
        positive_real("1/(s+1)")


def test_result_is_frozen():
    r = positive_real(tf([1], [1, 1]))
    assert isinstance(r, PositiveRealResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.is_spr = False


def test_static_gain():
    # Z = D with no states: PR iff D + D^T >= 0, SPR iff > 0.
    empty = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)))
    assert positive_real((*empty, [[2.0]])).is_spr
    assert not positive_real((*empty, [[-1.0]])).is_pr


def test_agrees_with_control_ispassive_when_cvxopt_is_installed():
    pytest.importorskip("cvxopt")
    for Z in (tf([1], [1, 1]), tf([1], [1, 1, 1]), tf([1, 2], [1, 1]), mrac_error_block()):
        r = positive_real(Z, lmi=True)
        assert r.lmi_pr == r.is_pr


# --- rrarm.stability.linear -----------------------------------------------------------------------------


def test_reference_model_and_plant_match_eqs_24_25():
    Wm, Gp = reference_model(), linear_plant()
    np.testing.assert_array_equal(Wm.A, [[0, 1], [-25, -8]])
    np.testing.assert_array_equal(Gp.A, [[0, 1], [-25, -3]])
    for G in (Wm, Gp):
        np.testing.assert_array_equal(G.B, [[0], [1]])
        np.testing.assert_array_equal(G.C, [[1, 0]])
        assert control.dcgain(G) == pytest.approx(1 / 25)
    # s^2 + 8 s + 25 = (s + 4)^2 + 9;  s^2 + 3 s + 25 = (s + 1.5)^2 + 22.75.
    np.testing.assert_allclose(np.sort_complex(Wm.poles()), [-4 - 3j, -4 + 3j])
    r = np.sqrt(22.75)
    np.testing.assert_allclose(np.sort_complex(Gp.poles()), [-1.5 - r * 1j, -1.5 + r * 1j])


def test_lyapunov_P_solves_the_equation():
    rng = np.random.default_rng(7)
    M = rng.standard_normal((4, 4))
    A_rand = M - (np.abs(np.linalg.eigvals(M)).max() + 1) * np.eye(4)  # Hurwitz
    Q = np.diag([1.0, 2.0, 3.0, 4.0])
    for A, Qi in ((A_m, None), (A_m, np.diag([10.0, 1.0])), (A_rand, Q)):
        P = lyapunov_P(A, Qi)
        Qi = np.eye(A.shape[0]) if Qi is None else Qi
        assert np.abs(A.T @ P + P @ A + Qi).max() < 1e-10
        np.testing.assert_array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0
    # Companion form with Q = I: p12 = 1/50, p22 = (1 + 2 p12)/16, p11 = 8 p12 + 25 p22.
    np.testing.assert_allclose(lyapunov_P(A_m), [[1.785, 0.02], [0.02, 0.065]], rtol=1e-12)


@pytest.mark.parametrize("A", [[[0, 1], [-25, 3]], [[0, 1], [-1, 0]], [[1, 0], [0, -2]]])
def test_lyapunov_P_raises_for_non_hurwitz(A):
    with pytest.raises(ValueError, match="not Hurwitz"):
        lyapunov_P(np.array(A, dtype=float))


def test_lyapunov_P_raises_for_bad_Q():
    with pytest.raises(ValueError, match="positive definite"):
        lyapunov_P(A_m, np.diag([1.0, -1.0]))


@pytest.mark.parametrize("Q", [None, np.diag([10.0, 1.0]), np.diag([1.0, 100.0])])
def test_mrac_error_block_is_spr(Q):
    # KYP with P from A_m^T P + P A_m = -Q and C = b^T P (so P b = C^T): SPR for every Q > 0.
    # Q = I: G = (0.065 s + 0.02) / (s^2 + 8 s + 25), lim w^2 Phi = -2 c A_m b = 1.
    r = positive_real(mrac_error_block(Q))
    assert r.is_spr and r.agree
    if Q is None:
        assert r.limit == pytest.approx(1.0)
        np.testing.assert_allclose(control.ss2tf(mrac_error_block()).num_array[0, 0][-2:],
                                   [0.065, 0.02], rtol=1e-12)


def test_table_II_constants():
    assert TABLE_II[0] == JointPID(PIDGains(-37.81, -78.28, -4.541, 974.0),
                                   PIDGains(-2.00, -315.0, 0.0, 100.0))
    assert TABLE_II[1] == JointPID(PIDGains(-32.93, -67.78, -3.955, 921.0),
                                   PIDGains(-1.882, -98.42, 0.0, 100.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        TABLE_II[0].position.Kp = 0.0
    # eq. 27 at s = j: Kp + Ki / j + Kd N j / (j + N).
    g = TABLE_II[0].position
    assert g.tf()(1j) == pytest.approx(g.Kp + g.Ki / 1j + g.Kd * g.N * 1j / (1j + g.N))


@pytest.mark.parametrize("pid", TABLE_II)
def test_hybrid_error_model_matches_its_transfer_function(pid):
    # G_h = G_mrac / (1 - K W_m), K = C_q + s C_qd (linear.hybrid_error_model docstring),
    # built here from python-control's TF algebra.
    H = hybrid_error_model(pid)
    K = pid.position.tf() + s * pid.velocity.tf()
    Gh = control.ss2tf(mrac_error_block()) * control.feedback(1, K * control.tf([1], [1, 8, 25]),
                                                               sign=1)
    w = np.logspace(-3, 4, 29)
    np.testing.assert_allclose(H(1j * w), Gh(1j * w), rtol=1e-9)
    # Minimal (no hidden modes), stable, and G_h(0) = 0 from the position integrator.
    n = H.nstates
    assert np.linalg.matrix_rank(control.ctrb(H.A, H.B)) == n
    assert np.linalg.matrix_rank(control.obsv(H.A, H.C)) == n
    assert np.all(H.poles().real < 0)
    assert abs(H(0j)) < 1e-12


def test_hybrid_error_model_joint_1_is_pr_not_spr():
    r = positive_real(hybrid_error_model(TABLE_II[0]))
    assert r.is_pr and not r.is_spr and r.hurwitz and r.agree
    assert r.margin == pytest.approx(0.0, abs=1e-12) and r.w_min == pytest.approx(0.0)
    assert r.crossings == pytest.approx((0.0,), abs=1e-9)
    assert "singular at w = 0" in r.reason


def test_hybrid_error_model_joint_2_is_not_pr():
    H = hybrid_error_model(TABLE_II[1])
    r = positive_real(H)
    assert not r.is_pr and not r.is_spr and r.hurwitz and r.agree
    # Independent check with python-control's frequency response on a fine linear grid.
    w = np.linspace(1e-3, 2.0, 4001)
    phi = 2 * np.real(control.frequency_response(H, w).complex).ravel()
    assert r.margin == pytest.approx(phi.min(), rel=1e-4)
    assert r.w_min == pytest.approx(w[np.argmin(phi)], abs=1e-3)
    assert r.margin == pytest.approx(-5.4573e-5, rel=1e-3)
    assert r.w_min == pytest.approx(0.615, abs=1e-3)
    # Negative on (0, w_c) and positive beyond: w_c is the crossing the pencil reports.
    w_c = r.crossings[-1]
    assert w_c == pytest.approx(1.2058, abs=1e-3)
    assert np.all(phi[(w > 1e-2) & (w < w_c - 1e-3)] < 0) and np.all(phi[w > w_c + 1e-3] > 0)


def test_hybrid_without_position_integral_is_spr():
    # The counterpart of the two tests above: drop Ki_q and G_h(0) != 0, and SPR comes back.
    for pid in TABLE_II:
        pid0 = dataclasses.replace(pid, position=dataclasses.replace(pid.position, Ki=0.0))
        H = hybrid_error_model(pid0)
        assert abs(H(0j)) > 1e-5
        assert positive_real(H).is_spr


def test_runtime_modules_do_not_import_sympy():
    code = ("import sys, rrarm.stability.linear, rrarm.stability; "
            "sys.exit(1 if 'sympy' in sys.modules else 0)")
    root = Path(__file__).resolve().parents[2]  # python -c puts the cwd on sys.path
    assert subprocess.run([sys.executable, "-c", code], cwd=root).returncode == 0
