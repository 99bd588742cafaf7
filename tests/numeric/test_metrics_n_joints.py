"""The analysis layer over n joints (n = 1, 2, 3) on synthetic results, against values worked out by
hand: IAE and max |e| after settling per joint, step responses per joint, the base-parameter error
through the robot's manifest (rr, planar3), figures with one panel per joint and units by joint
type (rp's prismatic joint in metres), timeseries columns and the summary table."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import rrarm
from rrarm.analysis import metrics as M
from rrarm.analysis import plots
from rrarm.analysis.expect import base_parameter_relative_error, check_expect
from rrarm.analysis.report import summary, write_timeseries
from rrarm.sim.result import SimResult


def make_result(t, q, q_d, meta=None, xc=None, xc_names=(), p=None) -> SimResult:
    """A SimResult of n = q.shape[1] joints; velocities by finite differences, zero torque."""
    t, q, q_d = np.asarray(t, float), np.asarray(q, float), np.asarray(q_d, float)
    N, n = q.shape
    return SimResult(name=f"n{n}", t=t, q=q, qd=np.gradient(q, t, axis=0), tau=np.tile(np.arange(1.0, n + 1), (N, 1)),
                     xc=np.zeros((N, 0)) if xc is None else np.asarray(xc, float), xc_names=list(xc_names),
                     desired={"q_d": q_d, "qd_d": np.gradient(q_d, t, axis=0), "qdd_d": np.zeros((N, n))},
                     p=np.zeros((N, 0)) if p is None else np.asarray(p, float), meta=dict(meta or {}))


def grid(t_end: float, dt: float = 1e-3) -> np.ndarray:
    return np.arange(round(t_end / dt) + 1) * dt


@pytest.mark.parametrize("n", [1, 2, 3])
def test_iae_and_settled_maximum_per_joint(n):
    # e_i = i e^-t (i = 1..n): IAE_i = i (1 - e^-10), max |e_i| after 10 % of 10 s = i e^-1.
    t = grid(10.0)
    e = np.column_stack([(i + 1) * np.exp(-t) for i in range(n)])
    m = M.metrics(make_result(t, e, np.zeros_like(e), meta={"plant": "linear"}))
    assert len(m["joints"]) == n
    for i, joint in enumerate(m["joints"]):
        assert joint["iae"] == pytest.approx((i + 1) * (1 - math.exp(-10)), rel=1e-6)
        assert joint["max_abs_e_settled"] == pytest.approx((i + 1) * math.exp(-1), rel=1e-9)
        assert joint["max_abs_tau"] == pytest.approx(i + 1)
    assert m["max_abs_e_settled"] == pytest.approx(n * math.exp(-1), rel=1e-9)


@pytest.mark.parametrize("n", [1, 3])
def test_step_response_of_the_last_joint(n):
    # The last joint's q_d steps 0 -> 1 at t = 1, q follows with time constant 0.2: no overshoot,
    # 2 % settling time 0.2 ln 50; the other joints hold still and report no step.
    t = grid(4.0)
    q_d = np.zeros((len(t), n))
    q_d[t >= 1.0 - 1e-12, -1] = 1.0
    q = np.zeros_like(q_d)
    q[:, -1] = np.where(t >= 1.0, 1 - np.exp(-(t - 1.0) / 0.2), 0.0)
    m = M.metrics(make_result(t, q, q_d), switch_times={n - 1: [1.0]})
    (step,) = m["steps"]
    assert step["joint"] == n - 1 and step["step"] == pytest.approx(1.0)
    assert step["overshoot_pct"] == pytest.approx(0.0, abs=1e-12)
    assert step["settling_time"] == pytest.approx(0.2 * math.log(50), abs=2e-3)
    with pytest.raises(ValueError, match=f"joints are 0..{n - 1}"):
        M.metrics(make_result(t, q, q_d), switch_times={n: [1.0]})


def test_switch_times_of_one_pulse_train_per_joint():
    class Train:
        def __init__(self, times):
            self.times = times

        def switch_times(self, t_final):
            return [s for s in self.times if s < t_final]
    ref = SimpleNamespace(pulse_trains=lambda: (("r1", Train([1.0])), ("r2", Train([])), ("r3", Train([2.0, 9.0]))))
    assert M.switch_times_of(ref, 5.0) == {0: [1.0], 1: [], 2: [2.0]}
    assert M.switch_times_of(object(), 5.0) == {}


# planar3's standard theta at its defaults (m = 10, 5, 2.5; lc = L/2 of L = 1, 0.8, 0.5; I = m L^2 / 12):
# m_i, mx_i = m_i lc_i, Izz_i = I_i + m_i lc_i^2, and its base combinations (manifest theta_b)
# L1 (m2 + m3) + mx1, L1^2 (m2 + m3) + Izz1, L2 m3 + mx2, L2^2 m3 + Izz2, mx3, Izz3.
PLANAR3_THETA = [10.0, 5.0, 10 / 3, 5.0, 2.0, 16 / 15, 2.5, 0.625, 5 / 24]
PLANAR3_BASE = [12.5, 65 / 6, 4.0, 8 / 3, 0.625, 5 / 24]


def adaptive_result(robot_name: str, theta_hat) -> SimResult:
    robot = rrarm.Robot.load(robot_name)
    N = 5
    t = np.linspace(0.0, 1.0, N)
    q = np.zeros((N, robot.n))
    hat = np.tile(np.asarray(theta_hat, float), (N, 1))
    return make_result(t, q, q, meta={"plant": "arm", "robot": robot_name}, xc=hat,
                       xc_names=[f"theta_hat{k + 1}" for k in range(hat.shape[1])], p=np.tile(robot.p, (N, 1)))


def test_planar3_base_parameters_through_its_manifest():
    robot = rrarm.Robot.load("planar3")
    np.testing.assert_allclose(robot.theta, PLANAR3_THETA, rtol=1e-12)
    np.testing.assert_allclose(M.base_of(PLANAR3_THETA, robot), PLANAR3_BASE, rtol=1e-12)
    # m3 (theta7) off by 0.1 moves the base parameters by 0.1 (L1, L1^2, L2, L2^2, 0, 0).
    hat = np.array(PLANAR3_THETA)
    hat[6] += 0.1
    r = adaptive_result("planar3", hat)
    expected = 0.1 * math.sqrt(1 + 1 + 0.8**2 + 0.8**4) / np.linalg.norm(PLANAR3_BASE)
    m = M.metrics(r)
    assert m["base_parameters"]["relative_error"] == pytest.approx(expected, rel=1e-10)
    assert m["base_parameters"]["names"][0] == robot.manifest["theta_b"][0]
    assert m["theta"]["names"] == list(robot.theta_names)
    assert base_parameter_relative_error(r) == pytest.approx(expected, rel=1e-10)
    # m1 (theta1) is not identifiable at all: the base parameters do not see it.
    hat = np.array(PLANAR3_THETA)
    hat[0] += 3.0
    assert M.metrics(adaptive_result("planar3", hat))["base_parameters"]["relative_error"] == pytest.approx(0, abs=1e-14)


def test_geometry_enters_the_base_parameters():
    """Broken variant: B evaluated at other lengths than the plant's gives another error."""
    robot = rrarm.Robot.load("planar3")
    hat = np.array(PLANAR3_THETA)
    hat[6] += 0.1
    right = M.base_of(hat, robot) - M.base_of(PLANAR3_THETA, robot)
    long = robot.with_parameters(L1=2.0).p
    wrong = M.base_of(hat, robot, long) - M.base_of(PLANAR3_THETA, robot, long)
    np.testing.assert_allclose(right, 0.1 * np.array([1.0, 1.0, 0.8, 0.64, 0, 0]), atol=1e-14)
    assert abs(wrong[1] - right[1]) == pytest.approx(0.3, abs=1e-12)         # L1^2: 4 - 1


def test_rr_base_parameters_and_friction_through_the_manifest():
    theta = rrarm.RRArm().theta_friction                  # 9 + d1, d2
    hat = theta.copy()
    hat[0] += 0.5                                         # theta1 enters theta1 + theta2 + theta5
    t = theta                                             # docs/design.md §2's combinations, by hand
    base_true = [t[0] + t[1] + t[4], t[2] + t[5], t[3], t[6] + t[7], t[8], t[9], t[10]]
    expected = 0.5 / np.linalg.norm(base_true)
    m = M.metrics(adaptive_result("rr", hat))
    assert m["base_parameters"]["relative_error"] == pytest.approx(expected, rel=1e-12)
    assert m["base_parameters"]["names"][-2:] == ["d1", "d2"] and len(m["base_parameters"]["names"]) == 7


def test_figures_have_one_panel_per_joint_and_units_by_joint_type():
    t = grid(1.0, 0.01)
    for n, meta in ((1, {"plant": "linear"}), (3, {"plant": "arm", "robot": "planar3"})):
        q = np.column_stack([np.sin(t + k) for k in range(n)])
        r = make_result(t, q, 0 * q, meta=meta)
        figs = plots.figures_for(r)
        labels = [ax.get_ylabel() for ax in figs["joint_angles.png"].axes]
        assert labels == [f"q{i + 1} (rad)" for i in range(n)]
        assert len(figs["tracking_errors.png"].axes) == 2 * n
        assert len(figs["torques.png"].axes) == n
    q = np.column_stack([np.sin(t), 0.1 * t])
    rp = make_result(t, q, 0 * q, meta={"plant": "arm", "robot": "rp"})
    assert [ax.get_ylabel() for ax in plots.joint_angles(rp).axes] == ["q1 (rad)", "q2 (m)"]
    assert [ax.get_ylabel() for ax in plots.torques(rp).axes] == ["tau1 (N m)", "tau2 (N)"]
    assert plots.tracking_errors(rp).axes[3].get_ylabel() == "edot2 (m/s)"
    assert plots.joint_angles(rp).get_suptitle().startswith("Joint positions")


def test_theta_hat_figure_is_labelled_with_the_robots_names():
    hat = np.array(PLANAR3_THETA)
    fig = plots.theta_hat(adaptive_result("planar3", hat))
    labels = [ax.get_ylabel() for ax in fig.axes if ax.get_visible()]
    assert labels == [f"{name} ({unit})" for link in (1, 2, 3)
                      for name, unit in ((f"m{link}", "kg"), (f"mx{link}", "kg m"), (f"Izz{link}", "kg m^2"))]
    assert "eq. 22" not in fig.get_suptitle()
    assert len([ax for ax in plots.base_parameters(adaptive_result("planar3", hat)).axes if ax.get_visible()]) == 6


@pytest.mark.parametrize("n", [1, 3])
def test_timeseries_columns_and_summary_for_n_joints(tmp_path, n):
    t = grid(1.0, 0.1)
    q = np.column_stack([t * (k + 1) for k in range(n)])
    r = make_result(t, q, 0 * q, meta={"plant": "linear"})
    write_timeseries({"run": r}, tmp_path / "ts.csv")
    header = (tmp_path / "ts.csv").read_text().splitlines()[0].split(",")
    for key in ("q", "qd", "q_d", "e", "edot", "tau"):
        assert [h for h in header if h.rstrip("0123456789") == key] == [f"{key}{i + 1}" for i in range(n)]
    data = np.loadtxt(tmp_path / "ts.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, header.index(f"q{n}")], n * t)
    report = {"controllers": {"run": M.metrics(r)}, "expect": {}}
    scenario = SimpleNamespace(name="s", description="d", controller=SimpleNamespace(type="pd"))
    text = summary(scenario, report)
    assert f"IAE e{n}" in text and f"IAE e{n + 1}" not in text


def test_expect_bound_on_max_abs_e_sees_every_joint():
    t = grid(2.0, 0.01)
    e = np.zeros((len(t), 3))
    e[:, 2] = 0.5                                        # only joint 3 is off
    expect = SimpleNamespace(max_abs_e_after=(1.0, 0.1), base_rel_error_below=None, max_abs_tau_below=None)
    (check,) = check_expect(expect, make_result(t, e, 0 * e))
    assert check.value == pytest.approx(0.5) and not check.ok


def test_step_response_with_a_given_eps_and_window_slices_equals_the_default():
    """metrics() passes eps once for all switches and finds windows by bisection: the same numbers
    as step_response's own defaults, at switches on and between samples."""
    from rrarm.analysis.steps import step_response
    from rrarm.analysis.samples import time_eps
    t = np.linspace(0.0, 10.0, 1001)
    rng = np.random.default_rng(5)
    y_d = np.where(t >= 4.0, 1.0, 0.0)
    y = y_d + 0.1 * np.exp(-t) * rng.standard_normal(t.size)
    e = y - y_d
    eps = time_eps(t)
    for ts, te in ((4.0, 7.0), (4.005, 9.99), (0.0, np.inf), (9.99, np.inf)):
        a = step_response(t, y, y_d, e, ts, te)
        assert a == step_response(t, y, y_d, e, ts, te, eps=eps)
        # The window by an independent mask over the whole run (what bisection replaced).
        w = (t >= ts - eps) & (t < te - eps)
        before = np.flatnonzero(t < ts - eps)
        assert a["window_end"] == t[w][-1] and a["final"] == y_d[w][-1]
        assert a["peak_abs_e"] == np.abs(e[w]).max()
        assert a["before"] == (y_d[before[-1]] if before.size else y[0])
    # metrics() over several switches: each step's window ends at the next switch of any joint.
    r = make_result(t, y[:, None], y_d[:, None])
    steps = M.metrics(r, switch_times={0: [4.0, 6.0, 8.0]})["steps"]
    for k, (ts, te) in enumerate(((4.0, 6.0), (6.0, 8.0), (8.0, np.inf))):
        assert steps[k]["window_end"] == step_response(t, y, y_d, e, ts, te)["window_end"]
        assert steps[k]["peak_abs_e"] == step_response(t, y, y_d, e, ts, te)["peak_abs_e"]


def test_an_expect_window_after_the_end_of_the_run_is_not_applicable():
    """A run shorter than a bound's window (rrarm-sim --t-final 10 on a scenario expecting
    'max |e| after 80 s') is 'n/a', not a failure -- while a window that exists is still judged."""
    t = grid(2.0, 0.01)
    e = np.full((len(t), 2), 0.5)
    late = SimpleNamespace(max_abs_e_after=(5.0, 0.1), base_rel_error_below=None, max_abs_tau_below=None)
    (check,) = check_expect(late, make_result(t, e, 0 * e))
    assert check.ok is None and str(check).startswith("n/a")
    inside = SimpleNamespace(max_abs_e_after=(1.0, 0.1), base_rel_error_below=None, max_abs_tau_below=None)
    (check,) = check_expect(inside, make_result(t, e, 0 * e))
    assert check.ok is False
    r = make_result(t, e, 0 * e)
    report = {"controllers": {"controller": M.metrics(r)},
              "expect": {"controller": [dict(name="max |e| after 5 s", value=float("nan"), bound=0.1, ok=None)]}}
    scenario = SimpleNamespace(name="s", description="d", controller=SimpleNamespace(type="pd"))
    text = summary(scenario, report)
    assert "n/a  max |e| after 5 s" in text and "FAIL" not in text
