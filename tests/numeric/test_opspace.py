"""The generated operational-space functions (rrarm_rr_Mx, rrarm_rr_Vx, rrarm_rr_Gx, rrarm_rr_Yx) against the
lambdified SymPy derivation and against numpy products of arm.H, arm.J; the singular-configuration
errors; and the operational-space and force laws checked numerically (Vdot = -s^T K_D s at random
states, the damped branch, inverse kinematics, the path check)."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import rrarm
from rrarm.model.arm import SINGULAR_DET_J, ArmParameters
from rrarm.control import ForceControl, OperationalSpace, SingularityDamping
from rrarm.control.task_space import damped_inverse
from rrarm.model.symbolic import functions
from rrarm.model.workspace import check_path

RTOL = 1e-10
N = 400


def _lambdified(rr):
    import sympy as sp
    from derive.opspace import derive_opspace
    op = derive_opspace(rr.dynamics, rr.regressor)
    c = rr.chain
    args = [*c.q, *c.qd, *op.xrd, *op.xrdd, *c.parameters]
    out = {}
    for name, M in (("Mx", op.Mx), ("Vx", op.Vx), ("Gx", op.Gx), ("Yx", op.Yx)):
        f = sp.lambdify(args, list(M), "numpy", cse=True)
        rows, cols = M.shape

        def call(q, qd, xrd, xrdd, p, f=f, rows=rows, cols=cols):
            n = len(q)
            vals = f(*q.T, *qd.T, *xrd.T, *xrdd.T, *p)
            return np.stack([np.broadcast_to(np.asarray(v, float), (n,)) for v in vals], -1).reshape(n, rows, cols)
        out[name] = call
    return out


@pytest.fixture(scope="module")
def reference(rr):
    return _lambdified(rr)


def regular_states(rng, n, min_sin=0.1):
    """(q, qd, xrd, xrdd) with |sin q2| >= min_sin."""
    q = rng.uniform(-3, 3, (n, 2))
    bad = np.abs(np.sin(q[:, 1])) < min_sin
    q[bad, 1] = np.sign(np.sin(q[bad, 1]) + 1e-300) * 1.0
    return q, rng.uniform(-3, 3, (n, 2)), rng.uniform(-3, 3, (n, 2)), rng.uniform(-5, 5, (n, 2))


SIGNATURES = {"Mx": (["q", "p"], (2, 2)), "Vx": (["q", "qd", "p"], (2, 2)), "Gx": (["q", "p"], (2, 1)),
              "Yx": (["q", "qd", "xrd", "xrdd", "p"], (2, 9))}


def test_generated_signatures():
    from rrarm.model.generated import manifest
    info = manifest()["functions"]
    for name, (inputs, shape) in SIGNATURES.items():
        f = info[f"rrarm_rr_{name}"]
        assert [i["name"] for i in f["inputs"]] == inputs
        assert [tuple(o["shape"]) for o in f["outputs"]] == [shape] and f["outputs"][0]["name"] == name


@pytest.mark.parametrize("name", ["Mx", "Vx", "Gx", "Yx"])
def test_generated_against_sympy(name, backend, reference, helpers):
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(8):
        p = helpers.random_parameters(rng)
        q, qd, xrd, xrdd = regular_states(rng, N // 8)
        args = {"Mx": (q, p), "Vx": (q, qd, p), "Gx": (q, p), "Yx": (q, qd, xrd, xrdd, p)}[name]
        got = np.asarray(getattr(backend, name + "_batch")(*args))
        ref = reference[name](q, qd, xrd, xrdd, p)
        worst = max(worst, helpers.relative_error(got.reshape(ref.shape), ref))
        # single-state entry point == batch
        single = np.asarray(getattr(backend, name)(*(a[0] if a.ndim == 2 else a for a in args)))
        np.testing.assert_allclose(single.reshape(ref.shape[1:]), got.reshape(ref.shape)[0], rtol=1e-14, atol=0)
    assert worst <= RTOL, f"{name}: relative error {worst:.2e}"


def test_Mx_Vx_Gx_against_numpy_products(helpers):
    """M_x = J^-T H J^-1, V_x = J^-T (C - H J^-1 Jdot) J^-1, G_x = J^-T G from arm.H, arm.J, ..."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        arm = rrarm.RRArm(ArmParameters(*helpers.random_parameters(rng)))
        (q,), (qd,), (xrd,), (xrdd,) = regular_states(rng, 1)
        J = arm.J(q)
        Ji = np.linalg.inv(J)
        H, C, G, Jdot = arm.H(q), arm.C(q, qd), arm.G(q), arm.Jdot(q, qd)
        Mx = Ji.T @ H @ Ji
        Vx = Ji.T @ (C - H @ Ji @ Jdot) @ Ji
        Gx = Ji.T @ G
        for got, ref in ((arm.Mx(q), Mx), (arm.Vx(q, qd), Vx), (arm.Gx(q), Gx)):
            assert helpers.relative_error(got[None], ref[None]) < 1e-10
        # regressor identity with theta of eq. 22
        lhs = arm.Yx(q, qd, xrd, xrdd) @ arm.theta
        rhs = Mx @ xrdd + Vx @ xrd + Gx
        assert np.allclose(lhs, rhs, rtol=1e-10, atol=1e-10 * np.abs(rhs).max())
        # M_x symmetric positive definite
        assert np.allclose(Mx, Mx.T, rtol=1e-12) and np.all(np.linalg.eigvalsh(Mx) > 0)


def test_Mx_dot_minus_2Vx_is_skew_numerically():
    arm = rrarm.RRArm()
    rng = np.random.default_rng(5)
    for _ in range(10):
        (q,), (qd,), _, _ = regular_states(rng, 1, min_sin=0.3)
        h = 1e-6
        Mdot = (arm.Mx(q + h * qd) - arm.Mx(q - h * qd)) / (2 * h)
        S = Mdot - 2 * arm.Vx(q, qd)
        assert np.abs(S + S.T).max() < 1e-6 * max(1.0, np.abs(S).max())


@pytest.mark.parametrize("q2", [0.0, np.pi, -np.pi, 1e-8, np.pi - 1e-9, 2 * np.pi])
def test_singular_configuration_raises(q2, arm_backend):
    arm = rrarm.RRArm()
    q, qd = np.array([0.3, q2]), np.array([0.1, 0.2])
    calls = [lambda: arm.Mx(q), lambda: arm.Vx(q, qd), lambda: arm.Gx(q), lambda: arm.Yx(q, qd, qd, qd),
             lambda: arm.Mx_batch(np.array([[0.1, 1.0], q])), lambda: arm.Yx_batch(*(np.array([[0.1, 1.0], q]),) * 4)]
    for call in calls:
        with pytest.raises(ValueError, match="singular configuration"):
            call()


def test_just_outside_the_threshold_is_accepted():
    arm = rrarm.RRArm()
    q = np.array([0.3, 2 * SINGULAR_DET_J])
    assert np.all(np.isfinite(arm.Mx(q)))
    with pytest.raises(ValueError, match=r"\|det J\| = L1 L2 \|sin q2\|"):
        arm.Mx(np.array([0.3, 0.5 * SINGULAR_DET_J]))


def test_bad_input_still_names_the_argument():
    arm = rrarm.RRArm()
    with pytest.raises(ValueError, match="'q'.*NaN"):
        arm.Mx(np.array([0.1, np.nan]))
    with pytest.raises(ValueError, match="'q'"):
        arm.Gx(np.array([0.1, 0.2, 0.3]))


# -- the laws, numerically -------------------------------------------------------------------------------
def _circle_ref(t=0.7):
    from rrarm.sim.references import Circle
    sig = Circle(center=(0.8, 0.2), radius=0.25, period=4.0).signals(ca.DM(t))
    return {k: np.array(v).ravel() for k, v in sig.items()}


def _opspace(**kw):
    return OperationalSpace(K_D=np.array([[150.0, 20.0], [20.0, 90.0]]), lam=np.diag([8.0, 12.0]),
                            Gamma=np.diag(np.linspace(5.0, 50.0, 9)), theta_hat0=np.zeros(9), **kw)


def test_opspace_law_Vdot_is_minus_s_KD_s_at_random_states():
    """Along the true plant (forward dynamics of the arm) the implemented law and adaptive law give
    Vdot = s^T M_x sdot + 1/2 s^T Mdot_x s + theta_tilde^T Gamma^-1 theta_hat_dot = -s^T K_D s."""
    arm, ctl, fn = rrarm.RRArm(), _opspace(), functions()
    rng = np.random.default_rng(3)
    Gi = np.linalg.inv(ctl.Gamma)
    for _ in range(20):
        (q,), (qd,), _, _ = regular_states(rng, 1, min_sin=0.3)
        theta_hat = arm.theta + rng.normal(0, 5, 9)
        ref = {"x_d": arm.fk(q) + rng.normal(0, 0.05, 2), "xd_d": rng.normal(0, 0.5, 2), "xdd_d": rng.normal(0, 2, 2)}
        tau, theta_hat_dot = (np.array(v).ravel() for v in ctl.law(0.0, q, qd, theta_hat, ref))
        qdd = arm.forward_dynamics(q, qd, tau)
        J, Jdot = arm.J(q), arm.Jdot(q, qd)
        x_e, xd_e = arm.fk(q) - ref["x_d"], J @ qd - ref["xd_d"]
        s = xd_e + ctl.lam @ x_e
        xrdd = ref["xdd_d"] - ctl.lam @ xd_e
        sdot = J @ qdd + Jdot @ qd - xrdd
        h = 1e-6
        Mdot = (arm.Mx(q + h * qd) - arm.Mx(q - h * qd)) / (2 * h)
        Vdot = s @ arm.Mx(q) @ sdot + 0.5 * s @ Mdot @ s + (theta_hat - arm.theta) @ Gi @ theta_hat_dot
        expected = -s @ ctl.K_D @ s
        assert Vdot == pytest.approx(expected, rel=1e-6, abs=1e-8 * (1 + abs(expected)))


def test_opspace_regular_branch_is_the_generated_Yx_and_the_damped_branch_agrees_at_mu_0():
    """Outside the band the law uses rrarm_rr_Yx; the damped formula J#^T Y(q, qd, J# xrd, J#(xrdd -
    Jdot J# xrd)) equals it when mu = 0."""
    arm, ctl, fn = rrarm.RRArm(), _opspace(), functions()
    p = ca.DM(arm.p)
    rng = np.random.default_rng(9)
    for _ in range(10):
        (q,), (qd,), (xrd,), (xrdd,) = regular_states(rng, 1, min_sin=0.3)
        J, Jdot = fn.J(q, p), fn.Jdot(q, qd, p)
        Jp = damped_inverse(J, 0.0)
        qrd = ca.mtimes(Jp, xrd)
        Y_damped = np.array(ca.mtimes(Jp.T, fn.Y(q, qd, qrd, ca.mtimes(Jp, xrdd - ca.mtimes(Jdot, qrd)), p)))
        assert np.allclose(Y_damped, arm.Yx(q, qd, xrd, xrdd), rtol=1e-9, atol=1e-9)
        _, _, aux = ctl.task_law(q, qd, np.zeros(9), arm.fk(q), xrd, xrdd)
        assert float(aux["mu2"]) == 0.0


@pytest.mark.parametrize("q2", [0.0, np.pi, 0.02, -0.05])
def test_opspace_law_is_finite_and_damped_at_and_near_a_singularity(q2):
    arm, ctl = rrarm.RRArm(), _opspace()
    q, qd = np.array([0.4, q2]), np.array([0.3, -0.2])
    ref = _circle_ref()
    tau, theta_hat_dot = (np.array(v).ravel() for v in ctl.law(0.0, q, qd, arm.theta, ref))
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(theta_hat_dot))
    logged = {k: float(v) for k, v in ctl.logged(0.0, q, qd, arm.theta, ref).items() if k in ("det_J", "mu2")}
    w = abs(np.sin(q2))
    assert logged["det_J"] == pytest.approx(arm.params.L1 * arm.params.L2 * np.sin(q2), abs=1e-15)
    assert logged["mu2"] == pytest.approx(ctl.damping.mu_max**2 * (1 - (w / ctl.damping.w0) ** 2))


def test_damping_is_continuous_at_the_band_edge():
    d = SingularityDamping(w0=0.1, mu_max=0.03)
    f = ca.Function("mu2", [w := ca.SX.sym("w")], [d.mu2(w)])
    assert float(f(0.1 - 1e-12)) == pytest.approx(0.0, abs=1e-13)   # mu_max^2 * 2e-11
    assert float(f(0.1)) == 0.0 and float(f(0.0)) == pytest.approx(0.03**2)


@pytest.mark.parametrize("robot", ["rr", "planar3"])
def test_inverse_kinematics_inverts_the_task_coordinates_on_both_branches(robot):
    """desired_of_task's q_d, qd_d, qdd_d reproduce x, xd, xdd of a random joint motion on its branch
    (x, xd = J qd, xdd = J qdd + Jdot qd through the robot's numeric task functions)."""
    arm = rrarm.Robot.load(robot)
    n, m = arm.n, len(arm.theta_names)
    rng = np.random.default_rng(2)
    for elbow in (1, -1):
        ctl = OperationalSpace(K_D=np.eye(n), lam=np.eye(n), Gamma=np.eye(m), theta_hat0=np.zeros(m), model=arm,
                               elbow=elbow, phi_d=0.0 if n == 3 else None)
        for _ in range(10):
            q = np.array([rng.uniform(-2, 2), elbow * rng.uniform(0.3, 2.8), *rng.uniform(-2, 2, n - 2)])
            qd, qdd = rng.normal(0, 1, n), rng.normal(0, 1, n)
            x, J = arm.task_x(q), arm.task_J(q)
            xd, xdd = J @ qd, J @ qdd + arm.task_Jdot(q, qd) @ qd
            out = ctl.desired_of_task(ca.DM(x), ca.DM(xd), ca.DM(xdd))
            q_d, qd_d, qdd_d = (np.array(out[k]).ravel() for k in ("q_d", "qd_d", "qdd_d"))
            assert np.allclose(np.angle(np.exp(1j * (q_d - q))), 0, atol=1e-9)
            assert np.allclose(qd_d, qd, atol=1e-8) and np.allclose(qdd_d, qdd, atol=1e-7)


def test_force_law_Vdot_is_minus_KD_s2_at_random_states():
    """1-DOF eq. 16: V = 1/2 (m s^2 + m_tilde^2 / gamma), Vdot = -K_D s^2 (eq. 18)."""
    m, k_e = 2.0, 1000.0
    ctl = ForceControl(k_e=k_e, K_D=np.array([[40.0]]), lam=np.array([[7.0]]), Gamma=np.array([[30.0]]),
                       theta_hat0=np.zeros(1))
    rng = np.random.default_rng(4)
    for _ in range(20):
        x, xd, m_hat = rng.normal(0, 0.02), rng.normal(0, 0.1), rng.uniform(0, 4)
        ref = {"f_d": rng.uniform(0, 30), "fd_d": rng.normal(0, 5), "fdd_d": rng.normal(0, 20)}
        f, m_hat_dot = ctl.law(0.0, np.array([x, 0.0]), np.array([xd, 0.0]), np.array([m_hat]), ref)
        f, m_hat_dot = float(f[0]), float(m_hat_dot)
        xdd = (f - k_e * x) / m
        x_e, xd_e = x - ref["f_d"] / k_e, xd - ref["fd_d"] / k_e
        s = xd_e + 7.0 * x_e
        sdot = xdd - (ref["fdd_d"] / k_e - 7.0 * xd_e)
        Vdot = m * s * sdot + (m_hat - m) / 30.0 * m_hat_dot
        assert Vdot == pytest.approx(-40.0 * s**2, rel=1e-9, abs=1e-12)


def test_force_control_checks_its_shapes():
    with pytest.raises(ValueError, match="K_D must have shape"):
        ForceControl(k_e=1.0, K_D=np.eye(2), lam=np.eye(1), Gamma=np.eye(1), theta_hat0=np.zeros(1))
    with pytest.raises(ValueError, match=r"Gamma must be 9x9 for robot rr, got shape \(1, 1\)"):
        ForceControl(k_e=1.0, K_D=np.eye(2), lam=np.eye(2), Gamma=np.eye(1), theta_hat0=np.zeros(9), wall_x=1.0)
    with pytest.raises(ValueError, match="K_D must be 3x3 for robot planar3"):
        ForceControl(k_e=1.0, K_D=np.eye(2), lam=np.eye(3), Gamma=np.eye(9), theta_hat0=np.zeros(9), wall_x=1.0,
                     model=rrarm.Robot.load("planar3"), phi_d=0.0)
    with pytest.raises(ValueError, match="k_e must be positive"):
        ForceControl(k_e=0.0, K_D=np.eye(1), lam=np.eye(1), Gamma=np.eye(1), theta_hat0=np.zeros(1))


# -- the path check ----------------------------------------------------------------------------------------
def test_check_path_accepts_a_path_inside_and_names_the_first_bad_point():
    t = np.linspace(0, 1, 5)
    inside = np.array([[0.8, 0.2]] * 5)
    assert check_path(t, inside, 1.0, 0.5, 0.05) is None
    out = inside.copy()
    out[3] = [1.6, 0.0]
    msg = check_path(t, out, 1.0, 0.5, 0.05)
    assert "leaves the workspace at t = 0.75 s" in msg and "x_d = (1.6, 0) m" in msg and "> L1 + L2 = 1.5 m" in msg
    near = inside.copy()
    near[2] = [0.0, 0.52]
    msg = check_path(t, near, 1.0, 0.5, 0.05)
    assert "passes within 0.05 m of a singular configuration at t = 0.5 s" in msg and "folded" in msg
    inner = inside.copy()
    inner[1] = [0.1, 0.1]
    assert "< |L1 - L2| = 0.5 m" in check_path(t, inner, 1.0, 0.5, 0.05)
