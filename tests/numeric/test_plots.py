"""rrarm.analysis.plots: figures of short real runs are written as non-empty PNGs, show the right data, and
leave pyplot and the backend alone."""
from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from rrarm import ArmParameters, RRArm
from rrarm.analysis import plots
from rrarm.control import PID, TABLE_II, ModelReference, SlotineLi, Sum
from rrarm.analysis.metrics import base_of
from rrarm.sim.plants import ArmPlant
from rrarm.sim.references import Pulse, PulseTrains, Sinusoid
from rrarm.sim.simulate import ParameterEvent, simulate

PNG = b"\x89PNG\r\n\x1a\n"


def adaptive():
    return SlotineLi(K_D=100 * np.eye(2), lam=5 * np.eye(2), Gamma=10 * np.eye(9), theta_hat0=np.zeros(9))


@pytest.fixture(scope="module")
def adaptive_run():
    """4 s of the adaptive controller on the sinusoid; a 2 kg payload is grasped at 2 s."""
    event = ParameterEvent(2.0, tuple(ArmParameters().with_payload(2.0).vector()), "payload")
    return simulate(ArmPlant(), adaptive(), Sinusoid(), t_final=4.0, events=(event,), name="adaptive")


@pytest.fixture(scope="module")
def pulse_runs():
    """PID, MRAC and hybrid behind the reference model; r1 switches at 0, 2, 4 s, r2 at 1, 3 s."""
    ref = PulseTrains(Pulse(0.0, 12.5, 4.0, 2.0, 0.0), Pulse(0.0, -12.5, 4.0, 2.0, 1.0))
    controllers = {"PID": ModelReference(PID(TABLE_II)), "MRAC": ModelReference(adaptive()),
                   "PID+MRAC": ModelReference(Sum((PID(TABLE_II), adaptive())))}
    return {name: simulate(ArmPlant(), c, ref, t_final=5.0, name=name) for name, c in controllers.items()}


def assert_pngs(paths, names):
    assert sorted(p.name for p in paths) == sorted(names)
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(PNG) and len(data) > 5000, path


def test_figures_of_an_adaptive_run(tmp_path, adaptive_run):
    figs = plots.figures_for(adaptive_run)
    names = ["tracking_errors.png", "joint_angles.png", "torques.png", "theta_hat.png", "base_parameters.png"]
    assert sorted(figs) == sorted(names)
    assert_pngs(plots.save_figures(figs, tmp_path / "out"), names)


def test_figures_for_omits_theta_plots_without_theta_hat(tmp_path, pulse_runs):
    pid = pulse_runs["PID"]
    figs = plots.figures_for(pid)
    # PID behind the reference model on pulses: the commands r (paper Fig. 4), no estimates
    assert sorted(figs) == ["joint_angles.png", "reference_inputs.png", "torques.png", "tracking_errors.png"]
    with pytest.raises(ValueError, match="theta_hat"):
        plots.theta_hat(pid)
    with pytest.raises(ValueError, match="theta_hat"):
        plots.base_parameters(pid)
    assert_pngs(plots.save_figures(figs, tmp_path), list(figs))
    # the hybrid has theta_hat states (behind the reference model and PID states)
    assert "theta_hat.png" in plots.figures_for(pulse_runs["PID+MRAC"])


def test_compare_q1_of_three_runs(tmp_path, pulse_runs):
    fig = plots.compare_q1(pulse_runs, zoom=(1.5, 3.5))
    zoomed = [ax for ax in fig.axes if ax.get_xlim() == (1.5, 3.5)]
    assert len(zoomed) == 2
    # q_d1 plus one curve per run, on the q panels; one per run on the e panels
    assert sorted(len(ax.get_lines()) for ax in fig.axes) == [3, 3, 4, 4]
    lo, hi = zoomed[0].get_ylim()
    window = (pulse_runs["PID"].t >= 1.5) & (pulse_runs["PID"].t <= 3.5)
    inside = np.concatenate([r.q[window, 0] for r in pulse_runs.values()])
    assert lo <= inside.min() and inside.max() <= hi and hi - lo < 2 * (inside.max() - inside.min()) + 1e-6
    assert_pngs(plots.save_figures({"compare_q1": fig}, tmp_path), ["compare_q1.png"])


def test_theta_and_base_figures_show_estimates_and_truth(adaptive_run):
    r = adaptive_run
    fig = plots.theta_hat(r)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 9
    after = r.t >= 2.0 - 1e-9
    for k, ax in enumerate(panels):
        est, true = ax.get_lines()[:2]
        np.testing.assert_array_equal(est.get_ydata(), r.xc[:, k])
        assert true.get_linestyle() == "--"
        np.testing.assert_allclose(true.get_ydata()[~after], RRArm().theta[k], rtol=1e-14)
        np.testing.assert_allclose(true.get_ydata()[after], RRArm().with_payload(2.0).theta[k], rtol=1e-14)
        # the event is drawn as a vertical dotted line at 2 s
        assert any(line.get_linestyle() == ":" and np.allclose(line.get_xdata(), 2.0) for line in ax.get_lines())
    fig_b = plots.base_parameters(r)
    panels_b = [ax for ax in fig_b.axes if ax.get_visible()]
    assert len(panels_b) == 5
    base_hat = base_of(r.xc)
    for k, ax in enumerate(panels_b):
        est, true = ax.get_lines()[:2]
        np.testing.assert_allclose(est.get_ydata(), base_hat[:, k], rtol=1e-14)
        np.testing.assert_allclose(true.get_ydata()[after], RRArm().with_payload(2.0).theta_b[k], rtol=1e-14)


def test_plots_leave_pyplot_and_the_backend_alone(adaptive_run, tmp_path):
    import matplotlib.pyplot as plt
    backend, before = matplotlib.get_backend(), set(plt.get_fignums())
    figs = {**plots.figures_for(adaptive_run), "c.png": plots.compare_q1({"a": adaptive_run}, zoom=(1, 2))}
    assert set(plt.get_fignums()) == before            # nothing registered with pyplot, nothing to show
    assert matplotlib.get_backend() == backend
    fig = figs["c.png"]
    plots.save_figures({"c.png": fig}, tmp_path)
    assert len(fig.axes) == 0                           # closed (cleared) after saving
    assert set(plt.get_fignums()) == before
