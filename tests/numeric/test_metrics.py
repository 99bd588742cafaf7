"""rrarm.analysis.metrics against answers worked out by hand: integrals of known signals, step responses
with closed-form overshoot and settling time, the base-parameter combinations of docs/design.md §2,
the comparison of paper VII.C on constructed responses, and one short real adaptive run."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rrarm import ArmParameters, RRArm
from rrarm.analysis import metrics as M
from rrarm.sim.result import SimResult
from rrarm.sim.simulate import ParameterEvent


def make_result(t, q, q_d, xc=None, xc_names=(), p=None, events=(), name="synthetic") -> SimResult:
    """A SimResult from given q, q_d (N, 2); velocities by finite differences."""
    t = np.asarray(t, float)
    q, q_d = np.asarray(q, float), np.asarray(q_d, float)
    N = len(t)
    return SimResult(name=name, t=t, q=q, qd=np.gradient(q, t, axis=0), tau=np.zeros((N, 2)),
                     xc=np.zeros((N, 0)) if xc is None else np.asarray(xc, float), xc_names=list(xc_names),
                     desired={"q_d": q_d, "qd_d": np.gradient(q_d, t, axis=0), "qdd_d": np.zeros((N, 2))},
                     p=np.zeros((N, 0)) if p is None else np.asarray(p, float), events=tuple(events), meta={})


def grid(t_end: float, dt: float = 1e-3) -> np.ndarray:
    return np.arange(round(t_end / dt) + 1) * dt


# -- integrals --------------------------------------------------------------------------------------
def test_iae_ise_rms_and_settled_maximum_of_exponentials():
    t = grid(20.0)
    e = np.column_stack([np.exp(-t), -2.0 * np.exp(-2.0 * t)])      # e = q - q_d with q_d = 0
    m = M.metrics(make_result(t, e, np.zeros_like(e)))
    j1, j2 = m["joints"]
    # int_0^20 e^-t = 1 - e^-20, int e^-2t = (1 - e^-40)/2; int 2 e^-2t = 1 - e^-40, int 4 e^-4t = 1 - e^-80.
    # The trapezoid rule's error is h^2/12 |f'(b) - f'(a)| <= 1.4e-6 here.
    assert j1["iae"] == pytest.approx(1 - math.exp(-20), rel=1e-5)
    assert j1["ise"] == pytest.approx((1 - math.exp(-40)) / 2, rel=1e-5)
    assert j2["iae"] == pytest.approx(1 - math.exp(-40), rel=1e-5)
    assert j2["ise"] == pytest.approx(1 - math.exp(-80), rel=1e-5)
    assert j1["rms_e"] == pytest.approx(math.sqrt(0.5 / 20), rel=1e-5)
    assert j1["max_abs_e"] == pytest.approx(1.0) and j2["max_abs_e"] == pytest.approx(2.0)
    # default settling window: the first 10 % of the horizon (2 s)
    assert m["settle_window"] == pytest.approx(2.0)
    assert j1["max_abs_e_settled"] == pytest.approx(math.exp(-2), rel=1e-9)
    assert j2["max_abs_e_settled"] == pytest.approx(2 * math.exp(-4), rel=1e-9)
    assert m["max_abs_e_settled"] == pytest.approx(math.exp(-2), rel=1e-9)
    m5 = M.metrics(make_result(t, e, np.zeros_like(e)), settle_window=5.0)
    assert m5["joints"][0]["max_abs_e_settled"] == pytest.approx(math.exp(-5), rel=1e-9)
    json.dumps(m, allow_nan=False)


# -- step responses ---------------------------------------------------------------------------------
def test_first_order_step_settling_time_is_tau_ln50():
    tau, ts, y0, D = 0.5, 1.0, 0.2, 1.0
    t = grid(6.0)
    q_d1 = np.where(t < ts, y0, y0 + D)
    q1 = np.where(t < ts, y0, y0 + D * (1 - np.exp(-(t - ts) / tau)))
    zeros = np.zeros_like(t)
    m = M.metrics(make_result(t, np.column_stack([q1, zeros]), np.column_stack([q_d1, zeros])),
                  switch_times={0: [ts]})
    (step,) = m["steps"]
    assert step["joint"] == 0 and step["time"] == ts
    assert step["before"] == pytest.approx(y0) and step["final"] == pytest.approx(y0 + D)
    assert step["step"] == pytest.approx(D)
    assert step["overshoot_pct"] == 0.0 and step["peak_time"] is None
    # |q - final| = D e^{-t/tau} <= 0.02 D  <=>  t >= tau ln 50
    assert step["settling_time"] == pytest.approx(tau * math.log(50), abs=1e-5)
    assert step["peak_abs_e"] == pytest.approx(D) and step["peak_abs_e_time"] == pytest.approx(0.0, abs=1e-9)


def second_order_deviation(zeta: float, wn: float):
    """1 - (unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2)), for t >= 0."""
    wd = wn * math.sqrt(1 - zeta**2)

    def dev(s):
        return np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s))
    return dev, wd


def exact_settling_time(zeta: float, wn: float, band: float = 0.02) -> float:
    """Last time |dev| = band: dev's extrema are at k pi / wd with |dev| = e^{-zeta wn k pi / wd};
    after the last extremum above the band, dev is monotonic until the next one."""
    dev, wd = second_order_deviation(zeta, wn)
    k = 0
    while math.exp(-zeta * wn * (k + 1) * math.pi / wd) > band:
        k += 1
    a, b = k * math.pi / wd, (k + 1) * math.pi / wd
    sign = 1.0 if dev(a) > 0 else -1.0
    return brentq(lambda s: sign * dev(s) - band, a, b, xtol=1e-12)


@pytest.mark.parametrize("zeta", [0.3, 0.6])
def test_second_order_overshoot_and_settling_against_closed_forms(zeta):
    wn, ts, y0, D = 2.0, 2.0, 0.3, -0.5          # a negative step, behind a smooth desired signal
    dev, wd = second_order_deviation(zeta, wn)
    t = grid(14.0)
    s = np.clip(t - ts, 0.0, None)
    q_d1 = y0 + D * (1 - np.exp(-s / 0.02))       # reference-model-like: smooth, reaches y0 + D
    q1 = np.where(t < ts, y0, y0 + D * (1 - dev(s)))
    zeros = np.zeros_like(t)
    m = M.metrics(make_result(t, np.column_stack([q1, zeros]), np.column_stack([q_d1, zeros])),
                  switch_times={0: [ts]})
    (step,) = m["steps"]
    assert step["step"] == pytest.approx(D, rel=1e-9)
    expected_os = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert step["overshoot_pct"] == pytest.approx(expected_os, rel=1e-5)
    assert step["peak_time"] == pytest.approx(math.pi / wd, abs=1e-3)
    assert step["settling_time"] == pytest.approx(exact_settling_time(zeta, wn), abs=1e-4)


def test_step_window_ends_at_the_next_switch_of_any_joint():
    t = grid(8.0)
    q_d1 = np.where(t < 1.0, 0.0, 1.0)
    q1 = q_d1 + np.where(t > 4.0, 0.5, 0.0)       # a disturbance after joint 2's switch at 3 s
    q_d2 = np.where(t < 3.0, 0.0, 0.4)
    r = make_result(t, np.column_stack([q1, q_d2]), np.column_stack([q_d1, q_d2]))
    both = M.metrics(r, switch_times={0: [1.0], 1: [3.0]})["steps"]
    assert [(s["joint"], s["time"]) for s in both] == [(0, 1.0), (1, 3.0)]
    assert both[0]["window_end"] < 3.0 and both[0]["overshoot_pct"] == 0.0
    alone = M.metrics(r, switch_times={0: [1.0]})["steps"]
    assert alone[0]["overshoot_pct"] == pytest.approx(50.0)      # the window now reaches the bump
    assert alone[0]["settling_time"] is None                     # and it never comes back


def test_switch_without_a_step_and_switch_outside_the_run():
    t = grid(3.0)
    q = np.column_stack([0.1 * np.sin(5 * t), np.zeros_like(t)])
    steps = M.metrics(make_result(t, q, np.zeros_like(q)), switch_times={0: [1.0, 3.0, 7.0]})["steps"]
    assert len(steps) == 1                         # 3.0 is the last sample, 7.0 is past the end
    assert steps[0]["step"] == 0.0
    assert steps[0]["overshoot_pct"] is None and steps[0]["settling_time"] is None
    assert steps[0]["peak_abs_e"] == pytest.approx(0.1, rel=1e-4)
    with pytest.raises(ValueError, match="joint 2"):
        M.metrics(make_result(t, q, np.zeros_like(q)), switch_times={2: [1.0]})


def test_switch_times_of_pulse_trains():
    from rrarm.sim.references import Pulse, PulseTrains, Sinusoid
    ref = PulseTrains(Pulse(0.0, 12.5, 100.0, 50.0, 0.0), Pulse(0.0, -12.5, 100.0, 50.0, 10.0))
    assert M.switch_times_of(ref, 210.0) == {0: [0.0, 50.0, 100.0, 150.0, 200.0],
                                             1: [10.0, 60.0, 110.0, 160.0, 210.0]}
    assert M.switch_times_of(Sinusoid(), 210.0) == {}


# -- base parameters ----------------------------------------------------------------------------------
def design_base(th: np.ndarray) -> np.ndarray:
    """docs/design.md §2: theta1+theta2+theta5, theta3+theta6, theta4, theta7+theta8, theta9 (1-based)."""
    t = th.T
    return np.stack([t[0] + t[1] + t[4], t[2] + t[5], t[3], t[6] + t[7], t[8]], axis=-1)


def test_base_of_is_the_combinations_of_design_md():
    rng = np.random.default_rng(7)
    theta = rng.normal(size=9)
    np.testing.assert_allclose(M.base_of(theta), design_base(theta), rtol=0, atol=1e-14)
    batch = rng.normal(size=(4, 9))
    np.testing.assert_allclose(M.base_of(batch), np.array([design_base(b) for b in batch]), atol=1e-14)
    friction = rng.normal(size=11)
    np.testing.assert_allclose(M.base_of(friction), [*design_base(friction[:9]), *friction[9:]], atol=1e-14)
    assert M.base_names() == ["theta1 + theta2 + theta5", "theta3 + theta6", "theta4", "theta7 + theta8", "theta9"]
    with pytest.raises(ValueError):
        M.base_of(np.zeros(5))


def test_base_matrix_maps_the_regressor_onto_the_base_regressor():
    """Y theta == Y_b (B theta) for any theta (not only physical ones), at random states."""
    rng = np.random.default_rng(11)
    arm = RRArm()
    q, qd, qrd, qrdd = (rng.uniform(-3, 3, (16, 2)) for _ in range(4))
    theta = rng.normal(size=9)
    lhs = arm.Y_batch(q, qd, qrd, qrdd) @ theta
    rhs = arm.Y_b_batch(q, qd, qrd, qrdd) @ M.base_of(theta)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)
    p = ArmParameters(m1=3.0, m2=1.5, L1=0.8, L2=0.6, lc1=0.3, lc2=0.2, I1=0.1, I2=0.05)
    np.testing.assert_allclose(M.base_of(RRArm(p).theta), RRArm(p).theta_b, rtol=1e-14)


def test_parameter_errors_and_event_segments_on_constructed_data():
    """theta_hat held at the payload arm's theta while the plant changes to it at t = 2 s: before the
    event the base error is |theta_b(nominal) - theta_b(payload)|, after it zero."""
    t = grid(4.0)
    N = len(t)
    nominal, payload = ArmParameters(), ArmParameters().with_payload(2.0)
    p = np.where((t < 2.0)[:, None], nominal.vector(), payload.vector())
    hat = np.tile(RRArm(payload).theta, (N, 1))
    e = np.column_stack([np.exp(-t), np.zeros(N)])
    event = ParameterEvent(2.0, tuple(payload.vector()), "payload")
    r = make_result(t, e, np.zeros_like(e), xc=hat, xc_names=[f"theta_hat{i + 1}" for i in range(9)],
                    p=p, events=(event,))
    m = M.metrics(r)
    tb_nom, tb_pay = RRArm(nominal).theta_b, RRArm(payload).theta_b
    np.testing.assert_allclose(m["base_parameters"]["true"], tb_pay, rtol=1e-14)
    assert m["base_parameters"]["relative_error"] == pytest.approx(0.0, abs=1e-14)
    expected_initial = np.linalg.norm(tb_pay - tb_nom) / np.linalg.norm(tb_nom)
    assert m["base_parameters"]["relative_error_initial"] == pytest.approx(expected_initial, rel=1e-12)
    first, second = m["segments"]
    assert (first["label"], second["label"]) == ("start", "payload")
    np.testing.assert_allclose(first["parameters_end"]["base_parameters"]["true"], tb_nom, rtol=1e-14)
    assert first["parameters_end"]["base_parameters"]["relative_error"] == pytest.approx(expected_initial, rel=1e-12)
    assert second["parameters_start"]["base_parameters"]["relative_error"] == pytest.approx(0.0, abs=1e-14)
    # rel_error per entry: undefined (None) where the truth is 0 -- theta of a frictionless arm has none,
    # so check the abs errors instead
    np.testing.assert_allclose(first["parameters_end"]["base_parameters"]["abs_error"], np.abs(tb_pay - tb_nom))
    # tracking split over closed intervals: int_0^2 e^-t and int_2^4 e^-t, adding up to the whole
    assert first["joints"][0]["iae"] == pytest.approx(1 - math.exp(-2), rel=1e-6)
    assert second["joints"][0]["iae"] == pytest.approx(math.exp(-2) - math.exp(-4), rel=1e-6)
    assert first["joints"][0]["iae"] + second["joints"][0]["iae"] == pytest.approx(m["joints"][0]["iae"], rel=1e-12)
    json.dumps(m, allow_nan=False)


def test_metrics_of_a_real_adaptive_run_base_error_shrinks():
    from rrarm.control import SlotineLi
    from rrarm.sim.plants import ArmPlant
    from rrarm.sim.references import Sinusoid
    from rrarm.sim.simulate import simulate
    c = SlotineLi(K_D=100 * np.eye(2), lam=5 * np.eye(2), Gamma=10 * np.eye(9), theta_hat0=np.zeros(9))
    r = simulate(ArmPlant(), c, Sinusoid(), t_final=20.0)
    m = M.metrics(r)
    json.dumps(m, allow_nan=False)
    np.testing.assert_allclose(m["theta"]["true"], RRArm().theta, rtol=1e-14)
    np.testing.assert_allclose(m["base_parameters"]["true"], RRArm().theta_b, rtol=1e-14)
    np.testing.assert_allclose(m["theta"]["estimate"], r.xc[-1], rtol=1e-14)
    np.testing.assert_allclose(m["base_parameters"]["estimate"], design_base(r.xc[-1]), rtol=1e-12)
    b = m["base_parameters"]
    assert b["relative_error_initial"] == pytest.approx(1.0)          # theta_hat0 = 0
    assert b["relative_error"] < 0.5 * b["relative_error_initial"]
    history = M.base_error_history(r)
    n = len(history) // 4
    assert history[-n:].mean() < history[:n].mean()
    assert history[-1] == pytest.approx(b["relative_error"], rel=1e-12)
    late = r.t >= 2.0 - 1e-9                                           # default window: 10 % of 20 s
    assert m["max_abs_e_settled"] == pytest.approx(np.abs(r.e[late]).max(), rel=1e-14)
    assert m["max_abs_e_settled"] < np.abs(r.e).max()


# -- paper VII.C on constructed responses -------------------------------------------------------------
def constructed_run(name: str, A: float, tau: float, bump: float) -> SimResult:
    """Joint 1: q_d1 rises smoothly 0 -> 1 at 10 s; e1 = -A exp(-(t-10)/tau) on [10, 20), then a
    coupling bump bump (t-20) exp(1-(t-20)) (peak `bump` at 21 s) while joint 2 steps at 20 s."""
    t = grid(30.0)
    s1, s2 = np.clip(t - 10, 0, None), np.clip(t - 20, 0, None)
    q_d1 = np.where(t < 10, 0.0, 1 - np.exp(-s1 / 0.05))
    e1 = np.where((t >= 10 - 1e-9) & (t < 20 - 1e-9), -A * np.exp(-s1 / tau), 0.0)
    q1 = q_d1 + e1 + bump * s2 * np.exp(1 - s2)
    q_d2 = np.where(t < 20, 0.0, -0.5 * (1 - np.exp(-s2 / 0.05)))
    return make_result(t, np.column_stack([q1, q_d2]), np.column_stack([q_d1, q_d2]), name=name)


def constructed(pid=(0.3, 2.0, 0.0), mrac=(0.05, 1.0, 0.1), hybrid=(0.1, 0.3, 0.1)) -> dict:
    return {"pid": constructed_run("pid", *pid), "mrac": constructed_run("mrac", *mrac),
            "hybrid": constructed_run("hybrid", *hybrid)}


def test_compare_on_constructed_responses():
    cmp = M.compare(constructed(), joint=0, switches=(10.0, 20.0))
    json.dumps(cmp, allow_nan=False)
    for name, (A, tau, bump) in {"pid": (0.3, 2.0, 0.0), "mrac": (0.05, 1.0, 0.1), "hybrid": (0.1, 0.3, 0.1)}.items():
        a, b = cmp["controllers"][name]["switch_1"], cmp["controllers"][name]["switch_2"]
        assert a["step"] == pytest.approx(1.0)
        assert a["peak_abs_e"] == pytest.approx(A, rel=1e-9)
        # A e^{-s/tau} <= 0.02 (2 % of the 1 rad step)  <=>  s >= tau ln(A / 0.02)
        assert a["e_tol"] == pytest.approx(0.02)
        assert a["convergence_time"] == pytest.approx(tau * math.log(A / 0.02), abs=1e-4)
        assert a["decay_time"] == pytest.approx(tau * math.log(50), abs=1e-4)
        assert b["step"] == pytest.approx(0.0, abs=1e-12)
        assert b["overshoot_kind"] == "disturbance"
        assert b["overshoot_pct"] == pytest.approx(100 * bump, rel=1e-6, abs=1e-9)
        assert b["window_end"] == pytest.approx(29.999)
        assert b["other_joints"] == {"1": 0.0}           # q2 tracks its step exactly


ROLES = {"pid": "pid", "mrac": "mrac", "hybrid": "hybrid"}     # the labels of constructed()


def test_paper_claims_follow_the_numbers():
    claims = M.paper_claims(M.compare(constructed(), switches=(10.0, 20.0)), **ROLES)
    assert [c["confirmed"] for c in claims] == [True, True, True]
    assert all(isinstance(c["evidence"], str) and c["evidence"] for c in claims)
    # each claim fails on its own when its numbers say so
    slow_hybrid = M.paper_claims(M.compare(constructed(hybrid=(0.1, 3.0, 0.1)), switches=(10.0, 20.0)), **ROLES)
    assert [c["confirmed"] for c in slow_hybrid] == [False, True, True]
    small_pid = M.paper_claims(M.compare(constructed(pid=(0.04, 2.0, 0.0)), switches=(10.0, 20.0)), **ROLES)
    assert [c["confirmed"] for c in small_pid] == [True, False, True]
    bumpy_pid = M.paper_claims(M.compare(constructed(pid=(0.3, 2.0, 0.05)), switches=(10.0, 20.0)), **ROLES)
    assert [c["confirmed"] for c in bumpy_pid] == [True, True, False]
    # a tie is not "fastest": MRAC's and the hybrid's errors never leave the 0.02 band
    tie = M.paper_claims(M.compare(constructed(mrac=(0.01, 1.0, 0.1), hybrid=(0.015, 0.3, 0.1)), switches=(10.0, 20.0)), **ROLES)
    assert [c["confirmed"] for c in tie] == [False, True, True]
    assert M.paper_claims(M.compare(constructed(pid=(0.3, 2.0, 0.05)), switches=(10.0, 20.0)),
                          no_overshoot_pct=10.0, **ROLES)[2]["confirmed"]


def test_compare_with_runs_that_end_early_and_unclear_names():
    short = {k: SimResult(**{**v.__dict__, "t": v.t[:15001], "q": v.q[:15001], "qd": v.qd[:15001],
                             "tau": v.tau[:15001], "xc": v.xc[:15001], "p": v.p[:15001],
                             "desired": {n: a[:15001] for n, a in v.desired.items()}})
             for k, v in constructed().items()}
    cmp = M.compare(short, switches=(10.0, 20.0))
    assert cmp["controllers"]["pid"]["switch_2"] is None
    claims = M.paper_claims(cmp, **ROLES)
    assert claims[2]["confirmed"] is False and "not tested" in claims[2]["evidence"]
    assert claims[1]["confirmed"] is True
    runs = constructed()
    renamed = {"a": runs["pid"], "b": runs["mrac"], "c": runs["hybrid"]}
    with pytest.raises(ValueError, match="pass pid=NAME"):
        M.paper_claims(M.compare(renamed, switches=(10.0, 20.0)))
    assert [c["confirmed"] for c in M.paper_claims(M.compare(renamed, switches=(10.0, 20.0)),
                                                   pid="a", mrac="b", hybrid="c")] == [True, True, True]


def test_the_runs_roles_come_from_their_controller_types():
    """Paper VII.C's roles from the registry entries (comparison_role), never from the labels' text:
    a run labelled 'pid' that is an MRAC is the MRAC; a role two runs share is not assigned."""
    from rrarm.analysis.comparison import roles_of
    assert roles_of({"pid": "mrac", "x": "pid", "y": "hybrid"}) == {"mrac": "pid", "pid": "x", "hybrid": "y"}
    assert roles_of({"a": "mrac", "b": "mrac", "c": "pid"}) == {"pid": "c"}
    assert roles_of({"a": "adaptive", "b": "pd"}) == {}


def test_format_table():
    rows = [{"controller": "pid", "peak |e|": 0.123456, "ok": True, "t": None},
            {"controller": "mrac", "peak |e|": 2.0, "ok": False, "t": 1.5}]
    text = M.format_table(rows)
    lines = text.splitlines()
    assert len(lines) == 4
    assert [c.strip() for c in lines[0].strip("|").split(" | ")] == ["controller", "peak \\|e\\|", "ok", "t"]
    assert set(lines[1]) <= {"|", "-"}
    assert "0.1235" in lines[2] and "yes" in lines[2] and "n/a" in lines[2]
    assert "no" in lines[3] and "1.5" in lines[3]
    assert len({len(line) for line in lines}) == 1                   # aligned columns
    table = M.rich_table(rows, title="x")
    assert len(table.columns) == 4 and table.row_count == 2
    rows_cmp = M.comparison_rows(M.compare(constructed(), switches=(10.0, 20.0)))
    assert [r["controller"] for r in rows_cmp] == ["pid", "mrac", "hybrid"]
    assert "peak |e| 10s" in rows_cmp[0]
