"""The `fourier` reference (rrarm.sim.references.Fourier): its velocity and acceleration are the
time derivatives of its position (central differences of an independent NumPy evaluation of the
series), it is periodic, and a scenario tracks it on the compiled loop."""
from __future__ import annotations

import numpy as np
import pytest

from rrarm.sim.references import Fourier, sample_signals

A = ((0.3, -0.1, 0.05), (-0.2, 0.15, 0.02))
B = ((0.1, 0.2, -0.1), (0.05, -0.05, 0.1))
Q0 = (0.2, -0.4)
PERIOD = 4.0


def q_numpy(t):
    """q_d of the series, written from the formula: q0 + sum a/(w l) sin - b/(w l) cos."""
    w = 2 * np.pi / PERIOD
    a, b = np.array(A), np.array(B)
    out = np.array(Q0, float)
    for l in range(1, a.shape[1] + 1):
        out = out + a[:, l - 1] / (w * l) * np.sin(w * l * t) - b[:, l - 1] / (w * l) * np.cos(w * l * t)
    return out


def signals(ref, t):
    return {k: np.array(v, float).ravel() for k, v in ref.signals(t).items()}


def test_derivatives_and_period():
    ref = Fourier(Q0, A, B, PERIOD)
    h = 1e-4
    for t in (0.0, 0.37, 1.9, 3.3):
        s = signals(ref, t)
        np.testing.assert_allclose(s["q_d"], q_numpy(t), rtol=0, atol=1e-14)
        qd = (q_numpy(t + h) - q_numpy(t - h)) / (2 * h)
        np.testing.assert_allclose(s["qd_d"], qd, rtol=0, atol=1e-8)
        qdd = (signals(ref, t + h)["qd_d"] - signals(ref, t - h)["qd_d"]) / (2 * h)
        np.testing.assert_allclose(s["qdd_d"], qdd, rtol=0, atol=1e-7)
        np.testing.assert_allclose(signals(ref, t + PERIOD)["q_d"], s["q_d"], rtol=0, atol=1e-13)


def test_sampled_signals_are_the_series_at_every_time():
    """sample_signals(ref, t), all times at once: the formula's q_d, its central-difference
    derivatives, and the same numbers as signals() at each time."""
    ref, h = Fourier(Q0, A, B, PERIOD), 1e-4
    t = np.array([0.0, 0.37, 1.9, 3.3, 7.9])
    got = sample_signals(ref, t)
    assert all(v.shape == (len(t), 2) for v in got.values())
    np.testing.assert_allclose(got["q_d"], [q_numpy(x) for x in t], rtol=0, atol=1e-14)
    at = lambda x: sample_signals(ref, x)       # noqa: E731
    np.testing.assert_allclose(got["qd_d"], (at(t + h)["q_d"] - at(t - h)["q_d"]) / (2 * h), rtol=0, atol=1e-8)
    np.testing.assert_allclose(got["qdd_d"], (at(t + h)["qd_d"] - at(t - h)["qd_d"]) / (2 * h), rtol=0, atol=1e-7)
    for i, x in enumerate(t):
        for k, v in signals(ref, x).items():
            np.testing.assert_allclose(got[k][i], v, rtol=0, atol=1e-13)
    swapped = sample_signals(Fourier(Q0, A, (B[1], B[0]), PERIOD), t)        # broken variant: caught
    assert np.abs(swapped["q_d"] - got["q_d"]).max() > 1e-3


def test_sampled_signals_of_a_pulse_train():
    """Any reference: the commands r switch where Pulse says (low before the delay, high in the width)."""
    from rrarm.sim.references import Pulse, PulseTrains
    ref = PulseTrains(Pulse(0.0, 2.0, 10.0, 5.0, 1.0), Pulse(0.0, -1.0, 10.0, 5.0, 3.0))
    got = sample_signals(ref, [0.5, 2.0, 4.0, 7.0])
    assert set(got) == {"r"}
    np.testing.assert_array_equal(got["r"], [[0.0, 0.0], [2.0, 0.0], [2.0, -1.0], [0.0, -1.0]])


def test_broken_series_is_caught():
    """Broken variant: the coefficients of joint 2 swapped with those of joint 1 changes q_d."""
    ref = Fourier(Q0, (A[1], A[0]), B, PERIOD)
    assert np.abs(signals(ref, 0.37)["q_d"] - q_numpy(0.37)).max() > 1e-3


def test_rows_must_match():
    with pytest.raises(ValueError, match="one per joint"):
        Fourier(Q0, A[:1], B, PERIOD)


def test_scenario_tracks_it(tmp_path):
    import rrarm
    path = tmp_path / "f.yaml"
    start = [float(x) for x in q_numpy(0.0)]
    qd0 = [float(x) for x in signals(Fourier(Q0, A, B, PERIOD), 0.0)["qd_d"]]
    path.write_text(f"""name: fourier_track
robot: rr_standard
plant: {{type: arm, q0: [{start[0]!r}, {start[1]!r}], qd0: [{qd0[0]!r}, {qd0[1]!r}]}}
reference: {{type: fourier, period: {PERIOD}, q0: {list(Q0)}, a: {[list(r) for r in A]}, b: {[list(r) for r in B]}}}
controller: {{type: computed_torque, K_P: 400.0, K_D: 40.0}}
simulation: {{t_final: 2.0, dt: 0.001}}
""")
    result = rrarm.simulate(rrarm.load_scenario(path))
    expected = np.array([q_numpy(t) for t in result.t])
    assert np.abs(result.q - expected).max() < 1e-7


def test_spec_refuses_wrong_rows(tmp_path):
    import rrarm
    path = tmp_path / "bad.yaml"
    path.write_text("""name: bad
robot: rr_standard
plant: {type: arm}
reference: {type: fourier, period: 4.0, q0: [0, 0], a: [[0.1, 0.2]], b: [[0.1, 0.2]]}
controller: {type: computed_torque}
simulation: {t_final: 1.0, dt: 0.001}
""")
    with pytest.raises(rrarm.ScenarioError, match=r"reference\.a: .*one row per joint"):
        rrarm.load_scenario(path)
