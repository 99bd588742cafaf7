"""Figures of a run (paper Figs. 2, 5, 6, 10-14).  Every function returns a matplotlib Figure.

The figures are built with matplotlib's object API (``matplotlib.figure.Figure``), not pyplot:
no backend is selected, nothing is registered with a GUI, nothing is ever shown, and saving a
PNG goes through the Agg canvas whatever backend a notebook or application has set.  So this
module works headless and never changes the caller's backend; a Figure it returns still
displays inline in Jupyter.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from rrarm.analysis.decimate import envelope
from rrarm.analysis.metrics import arm_of, base_labels, base_of, theta_hat_of, theta_names, true_theta
from rrarm.analysis.run_robot import joint_types_of, unit
from rrarm.analysis.task_metrics import plant_mass

DPI = 120


def _figure(rows: int, cols: int, title: str, height: float = 2.2, width: float = 5.0):
    fig = Figure(figsize=(width * cols, height * rows + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    fig.suptitle(title)
    return fig, axes


def _events(ax, result) -> None:
    """Parameter events as vertical dotted lines."""
    for ev in result.events:
        ax.axvline(ev.time, color="0.4", linestyle=":", linewidth=1.0)


def _finish(axes, result, ylabels, cols: int = 1) -> None:
    for ax, label in zip(axes, ylabels):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        _events(ax, result)
    for ax in axes[-cols:]:
        ax.set_xlabel("t (s)")


def _title(result, what: str) -> str:
    return f"{what} — {result.name}" if result.name else what


def tracking_errors(result) -> Figure:
    """e_i and edot_i against t, one row per joint (paper Figs. 2, 6, 11); rad or m by joint type."""
    n = result.q.shape[1]
    fig, axes = _figure(n, 2, _title(result, "Tracking errors"))
    e, edot = result.e, result.edot
    labels = []
    for i in range(n):
        axes[2 * i].plot(*envelope(result.t, e[:, i]), linewidth=1.0)
        axes[2 * i + 1].plot(*envelope(result.t, edot[:, i]), linewidth=1.0)
        j = i + 1
        labels += [f"e{j} = q{j} - q_d{j} ({unit(result, i)})", f"edot{j} ({unit(result, i, 'qd')})"]
    _finish(axes, result, labels, cols=2)
    return fig


def _joints_title(result, revolute: str, mixed: str) -> str:
    return _title(result, revolute if set(joint_types_of(result)) == {"revolute"} else mixed)


def joint_angles(result) -> Figure:
    """q_i against the desired q_d,i, one panel per joint."""
    n = result.q.shape[1]
    fig, axes = _figure(n, 1, _joints_title(result, "Joint angles", "Joint positions"), width=8.0)
    for i, ax in enumerate(axes):
        ax.plot(*envelope(result.t, result.desired["q_d"][:, i]), "k--", linewidth=1.0, label=f"q_d{i + 1}")
        ax.plot(*envelope(result.t, result.q[:, i]), linewidth=1.2, label=f"q{i + 1}")
        ax.legend(loc="upper right", fontsize="small")
    _finish(axes, result, [f"q{i + 1} ({unit(result, i)})" for i in range(n)])
    return fig


def torques(result) -> Figure:
    """Applied joint torques tau_i (a force, in N, at a prismatic joint), one panel per joint."""
    n = result.q.shape[1]
    fig, axes = _figure(n, 1, _joints_title(result, "Joint torques", "Joint torques and forces"), width=8.0)
    for i, ax in enumerate(axes):
        ax.plot(*envelope(result.t, result.tau[:, i]), linewidth=1.0)
    _finish(axes, result, [f"tau{i + 1} ({unit(result, i, 'tau')})" for i in range(n)])
    return fig


def _estimate_grid(result, est: np.ndarray, true: np.ndarray | None, labels: list[str], title: str) -> Figure:
    n = est.shape[1]
    cols = 3 if n > 4 else 1
    rows = math.ceil(n / cols)
    fig, axes = _figure(rows, cols, title, height=1.9, width=4.2 if cols > 1 else 8.0)
    for k, ax in enumerate(axes):
        if k >= n:
            ax.set_visible(False)
            continue
        line, = ax.plot(*envelope(result.t, est[:, k]), linewidth=1.2, label="estimate")
        if true is not None:
            ax.plot(*envelope(result.t, true[:, k]), "--", color=line.get_color(), alpha=0.7, linewidth=1.0, label="true")
        ax.set_title(labels[k], fontsize="small")
        ax.grid(True, alpha=0.3)
        _events(ax, result)
    visible = [ax for k, ax in enumerate(axes) if k < n]
    for ax in visible[-cols:]:
        ax.set_xlabel("t (s)")
        ax.xaxis.set_tick_params(labelbottom=True)
    visible[0].legend(loc="best", fontsize="x-small")
    return fig


def _require_theta_hat(result) -> np.ndarray:
    hat = theta_hat_of(result)
    if hat is None:
        raise ValueError(f"run {result.name!r} has no theta_hat states (controller states: {result.xc_names})")
    return hat


def theta_hat(result) -> Figure:
    """The estimates theta_hat_1..9 (or ..11) of eq. 22 against time (paper Figs. 5, 10); the true
    values of the plant, changing at events, dashed."""
    hat = _require_theta_hat(result)
    true = true_theta(result, hat.shape[1])
    robot, _ = arm_of(result)
    names = theta_names(hat.shape[1], robot) if true is not None or robot is None else \
        [f"theta{k + 1}" for k in range(hat.shape[1])]
    labels = [f"{n} ({'hat' if true is None else 'hat / true'})" for n in names]
    paper = robot is None or robot.manifest.get("theta_kind") == "paper"     # rr's theta is eq. 22
    return _estimate_grid(result, hat, true, labels,
                          _title(result, "Parameter estimates theta_hat" + (" (eq. 22)" if paper else "")))


def base_parameters(result) -> Figure:
    """The base combinations of theta_hat (the identifiable parameters) against their true values,
    dashed, which change at events."""
    hat = _require_theta_hat(result)
    true = true_theta(result, hat.shape[1])
    robot, params = arm_of(result)       # the run's robot: its base combinations at its geometry
    return _estimate_grid(result, base_of(hat, robot, params), None if true is None else base_of(true, robot, params),
                          base_labels(hat.shape[1], robot), _title(result, "Base parameters"))


def _zoom_ylim(ax, curves, lo: float, hi: float) -> None:
    vals = [y[(t >= lo) & (t <= hi)] for t, y in curves]
    vals = np.concatenate([v for v in vals if v.size]) if any(v.size for v in vals) else np.array([])
    if vals.size:
        a, b = float(vals.min()), float(vals.max())
        pad = 0.05 * (b - a) if b > a else max(abs(a), 1e-6) * 0.05
        ax.set_ylim(a - pad, b + pad)


def compare_q1(results: dict, zoom=(195.0, 230.0), joint: int = 0) -> Figure:
    """q_j and e_j of several runs overlaid, the whole run and zoomed into ``zoom`` (paper Figs. 12-14);
    q_d,j of the first run dashed black."""
    if not results:
        raise ValueError("compare_q1 needs at least one run")
    j = joint + 1
    fig = Figure(figsize=(12, 7), layout="constrained")
    axes = fig.subplots(2, 2)
    fig.suptitle(f"Joint {j}: " + ", ".join(results))
    first = next(iter(results.values()))
    q_curves, e_curves = [(first.t, first.desired["q_d"][:, joint])], []
    for col, zoomed in enumerate((False, True)):
        ax_q, ax_e = axes[0, col], axes[1, col]
        ax_q.plot(*envelope(first.t, first.desired["q_d"][:, joint]), "k--", linewidth=1.0, label=f"q_d{j}")
        for name, r in results.items():
            ax_q.plot(*envelope(r.t, r.q[:, joint]), linewidth=1.2, label=name)
            ax_e.plot(*envelope(r.t, r.e[:, joint]), linewidth=1.2, label=name)
            if not zoomed:
                q_curves.append((r.t, r.q[:, joint]))
                e_curves.append((r.t, r.e[:, joint]))
        u = unit(first, joint)
        for ax, label in ((ax_q, f"q{j} ({u})"), (ax_e, f"e{j} ({u})")):
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            _events(ax, first)
        ax_e.set_xlabel("t (s)")
        if zoomed and zoom is not None:
            lo, hi = zoom
            for ax, curves in ((ax_q, q_curves), (ax_e, e_curves)):
                ax.set_xlim(lo, hi)
                _zoom_ylim(ax, curves, lo, hi)
            ax_q.set_title(f"zoom {lo:g}-{hi:g} s", fontsize="small")
        else:
            ax_q.set_title("whole run", fontsize="small")
        ax_q.legend(loc="best", fontsize="small")
    return fig


def figures_for(result) -> dict[str, Figure]:
    """{file name: Figure} of the figures that apply to this run: tracking errors, joint angles and
    torques always; theta_hat and base parameters only when the controller has theta_hat states."""
    figs = {"tracking_errors.png": tracking_errors(result), "joint_angles.png": joint_angles(result),
            "torques.png": torques(result)}
    if theta_hat_of(result) is not None:
        figs["theta_hat.png"] = theta_hat(result)
        figs["base_parameters.png"] = base_parameters(result)
    figs.update(task_figures_for(result))     # operational-space and force runs only
    return figs


def save_figures(figs: dict, folder) -> list[Path]:
    """Write every Figure as folder/NAME (PNG, dpi 120; '.png' added when missing), on all cores
    (rrarm.analysis.parallel_save), then close them (clear, and release from pyplot if pyplot made
    them).  Returns the paths written."""
    from rrarm.analysis.parallel_save import png_path, save_in_parallel
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [(png_path(folder, name), fig) for name, fig in figs.items()]
    try:
        save_in_parallel(jobs, lambda job: job[1].savefig(job[0], dpi=DPI, format="png"))
    finally:
        for _, fig in jobs:
            _close(fig)
    return [path for path, _ in jobs]


def _close(fig: Figure) -> None:
    import sys
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close(fig)          # a no-op for figures pyplot does not manage
    fig.clear()


# -- operational-space and force control (paper V.B, V.C) ---------------------------------------
def task_path(result) -> Figure:
    """The end-effector path x(t) against the desired path x_d(t) in the plane, with the
    workspace's singular circles |x| = L1 + L2 and |x| = |L1 - L2| (arm plants) and the start."""
    x, x_d = result.signals["x"], result.desired["x_d"]
    fig = Figure(figsize=(6.0, 6.0), layout="constrained")
    ax = fig.subplots()
    fig.suptitle(_title(result, "End-effector path"))
    ax.plot(x_d[:, 0], x_d[:, 1], "k--", linewidth=1.0, label="desired x_d")
    ax.plot(x[:, 0], x[:, 1], linewidth=1.2, label="x")
    ax.plot(x[0, 0], x[0, 1], "o", markersize=4, label="start")
    p = np.asarray(result.p)
    if p.ndim == 2 and p.shape[1] == 11:
        L1, L2 = p[0, 2], p[0, 3]
        phi = np.linspace(0, 2 * np.pi, 361)
        for r in (L1 + L2, abs(L1 - L2)):
            ax.plot(r * np.cos(phi), r * np.sin(phi), color="0.6", linewidth=0.8, linestyle=":")
        pad = 0.15 * max(np.ptp(x_d, axis=0).max(), np.ptp(x, axis=0).max(), 0.1)
        lo, hi = np.minimum(x.min(0), x_d.min(0)) - pad, np.maximum(x.max(0), x_d.max(0)) + pad
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def task_errors(result) -> Figure:
    """Task-space errors x - x_d and y - y_d (m), and |x_e| on a log scale."""
    x_e = result.x_e
    fig, axes = _figure(3, 1, _title(result, "Task-space errors"), width=8.0)
    axes[0].plot(*envelope(result.t, x_e[:, 0]), linewidth=1.0)
    axes[1].plot(*envelope(result.t, x_e[:, 1]), linewidth=1.0)
    axes[2].semilogy(result.t, np.maximum(np.linalg.norm(x_e, axis=1), 1e-16), linewidth=1.0)
    _finish(axes, result, ["x - x_d (m)", "y - y_d (m)", "|x_e| (m)"])
    return fig


def force_tracking(result) -> Figure:
    """Contact force f_e against the desired f_d (N), and the error f_e - f_d."""
    fig, axes = _figure(2, 1, _title(result, "Contact force"), width=8.0)
    axes[0].plot(*envelope(result.t, result.desired["f_d"]), "k--", linewidth=1.0, label="f_d")
    axes[0].plot(*envelope(result.t, result.signals["f_e"]), linewidth=1.2, label="f_e")
    axes[0].legend(loc="best", fontsize="small")
    axes[1].plot(*envelope(result.t, result.force_error), linewidth=1.0)
    _finish(axes, result, ["force (N)", "f_e - f_d (N)"])
    return fig


def mass_estimate(result) -> Figure:
    """m_hat against the true mass, or a_hat against m / k_e when the controller knows neither
    (1-DOF force control of eq. 16)."""
    ratio = "a_hat" in result.xc_names
    name = "a_hat" if ratio else "m_hat"
    fig, axes = _figure(1, 1, _title(result, "Estimate a_hat = (m / k_e)_hat" if ratio else "Mass estimate m_hat"),
                        width=8.0)
    axes[0].plot(*envelope(result.t, result.state(name)), linewidth=1.2, label=name)
    truth = plant_mass(result)
    if truth is not None and (truth[1] is not None or not ratio):
        m, k_e = truth
        axes[0].plot(*envelope(result.t, m / k_e if ratio else m), "--", linewidth=1.0,
                     label="m / k_e (true)" if ratio else "m (true)")
    axes[0].legend(loc="best", fontsize="small")
    _finish(axes, result, ["m / k_e (s^2)" if ratio else "m (kg)"])
    return fig


def singularity_margin(result) -> Figure:
    """|det J| of the controller's model and the damping mu used near singular configurations."""
    fig, axes = _figure(2, 1, _title(result, "Distance to singular configurations"), width=8.0)
    axes[0].plot(*envelope(result.t, np.abs(result.signals["det_J"])), linewidth=1.0)
    axes[1].plot(*envelope(result.t, np.sqrt(np.maximum(result.signals["mu2"], 0))), linewidth=1.0)
    _finish(axes, result, ["|det J| (units of the task)", "damping mu"])
    return fig


def task_figures_for(result) -> dict[str, Figure]:
    """The task-space figures that apply: path and errors (runs with x, x_d), the damping near
    singularities (det_J), contact force (f_e, f_d), the mass estimate (m_hat)."""
    figs = {}
    if result.x_e is not None:
        figs["task_path.png"] = task_path(result)
        figs["task_errors.png"] = task_errors(result)
    if "det_J" in result.signals and "mu2" in result.signals:
        figs["singularity.png"] = singularity_margin(result)
    if result.force_error is not None:
        figs["force.png"] = force_tracking(result)
    if "m_hat" in result.xc_names:
        figs["m_hat.png"] = mass_estimate(result)
    if "a_hat" in result.xc_names:
        figs["a_hat.png"] = mass_estimate(result)
    return figs
