"""rrarm.RRArm on both runtime paths (compiled extension, serialized fallback):

- the paper's default parameters (docs/design.md §2);
- H positive definite at random states;
- forward dynamics inverts inverse dynamics, both ways;
- the regressor and base parameters reproduce the dynamics numerically;
- per-call methods equal the batch forms.
"""
from __future__ import annotations

import numpy as np
import pytest

import rrarm

N_ARMS, N_STATES = 12, 100


@pytest.fixture
def arms(arm_backend, helpers):
    """RRArm instances with random positive parameters (every 4th with I = 0), built on the
    selected backend."""
    rng = np.random.default_rng(99)
    out = []
    for k in range(N_ARMS):
        p = helpers.random_parameters(rng, zero_inertia=(k % 4 == 0))
        out.append(rrarm.RRArm(**dict(zip(helpers.PARAMETER_NAMES, p))))
    return out


def test_backend_selection(arm_backend):
    """The fixture does select the path it claims (otherwise the tests below prove nothing)."""
    from rrarm.model.native import SerializedFunctions
    fn = rrarm.RRArm()._fn
    assert isinstance(fn, SerializedFunctions) == (arm_backend == "serialized"), type(fn)


def test_default_parameters_are_the_paper_s(arm_backend):
    arm = rrarm.RRArm()
    m1, m2, L1, L2 = 10.0, 2.5, 1.0, 0.5
    expected = [m1, m2, L1, L2, L1 / 2, L2 / 2, m1 * L1**2 / 12, m2 * L2**2 / 12, 9.81, 0.0, 0.0]
    np.testing.assert_allclose(arm.p, expected, rtol=1e-15, err_msg="defaults of docs/design.md §2 (paper VI.B, uniform rods)")
    # theta of eq. 22 at these values.
    lc1, lc2, I1, I2, g = expected[4:9]
    eq22 = [m1 * lc1**2, m2 * L1**2, m2 * lc2**2, m2 * L1 * lc2, I1, I2, m1 * lc1 * g, m2 * L1 * g, m2 * lc2 * g]
    np.testing.assert_allclose(arm.theta, eq22, rtol=1e-14)
    np.testing.assert_allclose(arm.theta_friction, eq22 + [0.0, 0.0], rtol=1e-14)


def test_keyword_parameters_reach_the_model(arm_backend):
    arm = rrarm.RRArm(m2=3.0, d1=0.4)
    assert arm.p[1] == 3.0 and arm.p[9] == 0.4
    np.testing.assert_allclose(arm.D, np.diag([0.4, 0.0]))
    assert arm.H([0.0, 0.0])[1, 1] != rrarm.RRArm().H([0.0, 0.0])[1, 1]


def test_H_positive_definite(arms):
    rng = np.random.default_rng(5)
    for arm in arms:
        Q = rng.uniform(-np.pi, np.pi, (N_STATES, 2))
        H = arm.H_batch(Q)
        np.testing.assert_allclose(H, np.swapaxes(H, 1, 2), rtol=0, atol=0, err_msg="H not symmetric")
        eig = np.linalg.eigvalsh(H)
        assert np.all(eig > 0), f"{arm}: H has eigenvalue {eig.min():.3g} at q = {Q[np.argmin(eig.min(axis=1))]}"
        np.linalg.cholesky(H)


def test_positive_definiteness_check_rejects_indefinite():
    """Broken variant: the same check on an indefinite 'inertia' (H with a sign slip off the
    diagonal, scaled up) fails."""
    H = rrarm.RRArm().H([0.3, 0.0])
    broken = H + 10 * np.array([[0.0, 1.0], [1.0, 0.0]])
    assert not np.all(np.linalg.eigvalsh(broken) > 0)


def test_forward_inverts_inverse_dynamics(arms, helpers):
    rng = np.random.default_rng(11)
    for arm in arms:
        Q, QD = rng.uniform(-3, 3, (2, N_STATES, 2))
        QDD = rng.uniform(-10, 10, (N_STATES, 2))
        TAU = rng.uniform(-30, 30, (N_STATES, 2))
        tau = arm.inverse_dynamics_batch(Q, QD, QDD)
        err = helpers.relative_error(arm.forward_dynamics_batch(Q, QD, tau), QDD)
        assert err <= 1e-10, f"{arm}: forward_dynamics(inverse_dynamics(qdd)) off by {err:.3g}"
        qdd = arm.forward_dynamics_batch(Q, QD, TAU)
        err = helpers.relative_error(arm.inverse_dynamics_batch(Q, QD, qdd), TAU)
        assert err <= 1e-10, f"{arm}: inverse_dynamics(forward_dynamics(tau)) off by {err:.3g}"


def test_inverse_dynamics_is_the_equation_of_motion(arms, helpers):
    """tau = H qdd + C qd + D qd + G (paper eq. 5) from the separate matrices."""
    rng = np.random.default_rng(12)
    for arm in arms:
        Q, QD, QDD = rng.uniform(-3, 3, (3, N_STATES, 2))
        tau = (np.einsum("nij,nj->ni", arm.H_batch(Q), QDD) + np.einsum("nij,nj->ni", arm.C_batch(Q, QD), QD)
               + QD @ arm.D.T + arm.G_batch(Q))
        err = helpers.relative_error(arm.inverse_dynamics_batch(Q, QD, QDD), tau)
        assert err <= 1e-12, f"{arm}: inverse_dynamics != H qdd + C qd + D qd + G ({err:.3g})"


def test_regressor_reproduces_dynamics(arms, helpers):
    """Y theta = H qrdd + C qrd + G;  Y_friction theta_friction adds D qrd;  Y_b theta_b = Y theta."""
    rng = np.random.default_rng(13)
    for arm in arms:
        Q, QD, QRD, QRDD = rng.uniform(-3, 3, (4, N_STATES, 2))
        rhs = (np.einsum("nij,nj->ni", arm.H_batch(Q), QRDD) + np.einsum("nij,nj->ni", arm.C_batch(Q, QD), QRD)
               + arm.G_batch(Q))
        Y = arm.Y_batch(Q, QD, QRD, QRDD)
        assert helpers.relative_error(Y @ arm.theta, rhs) <= 1e-12
        Yf = np.stack([arm.Y_friction(*s) for s in zip(Q, QD, QRD, QRDD)])
        assert helpers.relative_error(Yf @ arm.theta_friction, rhs + QRD @ arm.D.T) <= 1e-12
        assert helpers.relative_error(arm.Y_b_batch(Q, QD, QRD, QRDD) @ arm.theta_b, Y @ arm.theta) <= 1e-12


def test_theta_b_combinations(arms):
    """theta_b = [theta1+theta2+theta5, theta3+theta6, theta4, theta7+theta8, theta9] (docs/design.md §2)."""
    for arm in arms:
        t = arm.theta
        np.testing.assert_allclose(arm.theta_b, [t[0] + t[1] + t[4], t[2] + t[5], t[3], t[6] + t[7], t[8]], rtol=1e-14)


def test_Y_b_full_column_rank(arm_backend):
    rng = np.random.default_rng(14)
    arm = rrarm.RRArm()
    S = rng.uniform(-3, 3, (4, 20, 2))
    W = arm.Y_b_batch(*S).reshape(-1, 5)
    assert np.linalg.matrix_rank(W) == 5
    assert np.linalg.matrix_rank(arm.Y_batch(*S).reshape(-1, 9)) == 5


# -- per-call methods == batch forms --------------------------------------------------------------
# Every state-dependent method and its number of (2,) state arguments; arm.py promises a
# *_batch twin for each.
STATE_METHODS = {"H": 1, "C": 2, "G": 1, "forward_dynamics": 3, "inverse_dynamics": 3, "Y": 4,
                 "Y_friction": 4, "Y_b": 4, "fk": 1, "J": 1, "Jdot": 2}


@pytest.mark.parametrize("method", list(STATE_METHODS))
def test_per_call_equals_batch(arm_backend, method):
    arm = rrarm.RRArm(m1=3.0, m2=1.5, L1=0.8, L2=0.6, lc1=0.3, lc2=0.25, I1=0.1, I2=0.03, g=9.0, d1=0.2, d2=0.1)
    assert hasattr(arm, f"{method}_batch"), f"RRArm.{method} has no batch twin RRArm.{method}_batch"
    rng = np.random.default_rng(15)
    args = rng.uniform(-3, 3, (STATE_METHODS[method], 25, 2))
    batch = getattr(arm, f"{method}_batch")(*args)
    single = np.stack([getattr(arm, method)(*state) for state in zip(*args)])
    assert single.shape == batch.shape, f"{method}: per-call stacked {single.shape}, batch {batch.shape}"
    if arm_backend == "compiled" and f"{arm.manifest['prefix']}{method}_sc" not in arm.manifest["functions"]:
        np.testing.assert_array_equal(single, batch, err_msg=f"{method}: per-call != batch")   # same C code
    elif arm_backend == "compiled":
        # Batched through the trig-free twin (derive/trigfree.py): equal to rounding, not bit for bit.
        np.testing.assert_allclose(single, batch, rtol=1e-13, atol=1e-14, err_msg=f"{method}: per-call != batch")
    else:
        np.testing.assert_allclose(single, batch, rtol=1e-14, atol=1e-14, err_msg=f"{method}: per-call != batch")


@pytest.mark.parametrize("method", ["H", "C", "G", "forward_dynamics", "inverse_dynamics", "fk", "J", "Jdot"])
def test_arm_methods_equal_backend_with_arm_p(arm_backend, method, request):
    """RRArm passes its own parameter vector: arm.F(x) == backend.F(x, arm.p)."""
    fns = request.getfixturevalue(arm_backend)
    arm = rrarm.RRArm(m1=2.0, L2=0.7, lc2=0.2, d2=0.3)
    rng = np.random.default_rng(16)
    x = rng.uniform(-2, 2, (STATE_METHODS[method], 2))
    np.testing.assert_array_equal(getattr(arm, method)(*x), getattr(fns, method)(*x, arm.p))


def test_per_call_shapes_and_dtypes(arm_backend):
    arm = rrarm.RRArm()
    q, qd = np.array([0.4, -0.5]), np.array([0.1, 0.2])
    shapes = {"H": (arm.H(q), (2, 2)), "C": (arm.C(q, qd), (2, 2)), "G": (arm.G(q), (2,)), "D": (arm.D, (2, 2)),
              "Y": (arm.Y(q, qd, qd, q), (2, 9)), "Y_friction": (arm.Y_friction(q, qd, qd, q), (2, 11)),
              "Y_b": (arm.Y_b(q, qd, qd, q), (2, 5)), "theta": (arm.theta, (9,)), "theta_friction": (arm.theta_friction, (11,)),
              "theta_b": (arm.theta_b, (5,)), "forward_dynamics": (arm.forward_dynamics(q, qd, q), (2,)),
              "inverse_dynamics": (arm.inverse_dynamics(q, qd, q), (2,)), "fk": (arm.fk(q), (2,)), "J": (arm.J(q), (2, 2)),
              "Jdot": (arm.Jdot(q, qd), (2, 2))}
    for name, (value, shape) in shapes.items():
        assert isinstance(value, np.ndarray) and value.dtype == np.float64, f"{name}: {type(value)}"
        assert value.shape == shape, f"{name}: shape {value.shape}, expected {shape}"
    # Lists are accepted as well as arrays.
    np.testing.assert_array_equal(arm.H([0.4, -0.5]), arm.H(q))


def test_payload_is_a_point_mass_at_the_tip():
    """Independent of with_payload's own formula: a point mass m at the tip adds m J^T J to H and
    m g d(y_tip)/dq to G (its kinetic energy 1/2 m |J qd|^2, its potential m g y_tip)."""
    import rrarm
    rng = np.random.default_rng(7)
    arm = rrarm.RRArm()
    for m in (0.5, 2.0, 7.0):
        loaded = arm.with_payload(m)
        for _ in range(20):
            q = rng.uniform(-np.pi, np.pi, 2)
            J = arm.J(q)
            np.testing.assert_allclose(loaded.H(q), arm.H(q) + m * J.T @ J, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(loaded.G(q), arm.G(q) + m * arm.params.g * J[1], rtol=1e-12, atol=1e-12)
