"""Figures of operational-space and force runs (paper V.B, V.C): the tip's path against the desired
one (in the plane the desired path spans: a spatial circle in xz is drawn in xz), with the wall of a
force task and the singular circles of the two-link workspace; the error of every task coordinate
with its unit (m, rad, and the pose's orientation error, a pure number); the contact force; the
force law's estimate; the singularity measure |det J| (its unit from the task, rrarm.analysis.run_robot)
and the damping."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from rrarm.analysis.figure_layout import finish, grid, line, note_if_constant, place, title_of
from rrarm.analysis.run_robot import det_J_unit, task_coordinates
from rrarm.analysis.task_metrics import plant_mass


def _plane(coordinates, x_d: np.ndarray) -> tuple[int, int]:
    """The two position coordinates the desired path spans most (x, y for a planar task)."""
    position = [k for k, (_, u) in enumerate(coordinates) if u == "m"][:x_d.shape[1]]
    if len(position) <= 2:
        return position[0], position[1]
    spans = np.ptp(x_d[:, position], axis=0)
    a, b = sorted(np.argsort(-spans, kind="stable")[:2])
    return position[a], position[b]


def task_path(result) -> Figure:
    """The end-effector path x(t) against the desired path x_d(t) in the plane of the desired path,
    with the start, a force task's wall (x = wall_x, the side it pushes back from shaded) and, for
    the two-link arm plants, the workspace's singular circles |x| = L1 + L2 and |x| = |L1 - L2|."""
    x, x_d = np.asarray(result.signals["x"]), np.asarray(result.desired["x_d"])
    coordinates = task_coordinates(result)
    a, b = _plane(coordinates, x_d)
    fig = Figure(figsize=(6.0, 6.0))
    ax = fig.subplots()
    place(fig, 1, 1, sharex=False)
    fig.suptitle(title_of(result, "End-effector path"))
    ax.plot(x_d[:, a], x_d[:, b], "k--", linewidth=1.0, label="desired x_d")
    ax.plot(x[:, a], x[:, b], linewidth=1.2, label="x")
    ax.plot(x[0, a], x[0, b], "o", markersize=4, label="start")
    pad = 0.15 * max(np.ptp(x_d[:, [a, b]], axis=0).max(), np.ptp(x[:, [a, b]], axis=0).max(), 0.1)
    lo = np.minimum(x[:, [a, b]].min(0), x_d[:, [a, b]].min(0)) - pad
    hi = np.maximum(x[:, [a, b]].max(0), x_d[:, [a, b]].max(0)) + pad
    p = np.asarray(result.p)
    if (a, b) == (0, 1) and p.ndim == 2 and p.shape[1] == 11:
        L1, L2 = p[0, 2], p[0, 3]
        phi = np.linspace(0, 2 * np.pi, 361)
        for r in (L1 + L2, abs(L1 - L2)):
            ax.plot(r * np.cos(phi), r * np.sin(phi), color="0.6", linewidth=0.8, linestyle=":")
    wall = getattr((result.meta or {}).get("plant_model"), "wall_x", None)
    if wall is not None and a == 0:
        lo[0], hi[0] = min(lo[0], wall - pad), max(hi[0], wall + pad)
        ax.axvline(wall, color="0.25", linewidth=2.0, label=f"wall x = {wall:g} m")
        ax.axvspan(wall, wall + 100 * (hi[0] - lo[0]), color="0.85", zorder=0)   # to past any aspect-adjusted edge
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{coordinates[a][0]} ({coordinates[a][1]})")
    ax.set_ylabel(f"{coordinates[b][0]} ({coordinates[b][1]})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def _error_label(name: str, unit: str) -> str:
    if name.startswith("w"):            # the pose: x holds the orientation error e_o itself, x_d 0
        return f"e_o,{name[1:]} ({unit})"
    return f"{name} - {name}_d ({unit})"


def task_errors(result) -> Figure:
    """The error x - x_d of every task coordinate (m, rad or a pure number), and the tip position's
    error |p - p_d| (m) on a log scale."""
    x_e = result.x_e
    coordinates = task_coordinates(result)[:x_e.shape[1]]
    rows = len(coordinates) + 1
    pose = any(name.startswith("w") for name, _ in coordinates)
    fig, axes = grid(rows, 1, title_of(result, "Task-space errors" + (" (e_o: the orientation error)" if pose else "")),
                     height=2.2 if rows <= 4 else 1.7, width=8.0)
    for k in range(len(coordinates)):
        line(axes[k], result.t, x_e[:, k], linewidth=1.0)
    position = [k for k, (_, u) in enumerate(coordinates) if u == "m"]
    axes[-1].semilogy(result.t, np.maximum(np.linalg.norm(x_e[:, position], axis=1), 1e-16), linewidth=1.0)
    finish(axes, result, [_error_label(*c) for c in coordinates] + ["|p - p_d| (m)"])
    return fig


def force_tracking(result) -> Figure:
    """Contact force f_e against the desired f_d (N), and the error f_e - f_d."""
    fig, axes = grid(2, 1, title_of(result, "Contact force"), width=8.0)
    line(axes[0], result.t, result.desired["f_d"], "k--", linewidth=1.0, label="f_d")
    line(axes[0], result.t, result.signals["f_e"], linewidth=1.2, label="f_e")
    axes[0].legend(loc="best", fontsize="small")
    line(axes[1], result.t, result.force_error, linewidth=1.0)
    finish(axes, result, ["force (N)", "f_e - f_d (N)"])
    return fig


def mass_estimate(result) -> Figure:
    """m_hat against the true mass, or a_hat against m / k_e when the controller knows neither
    (1-DOF force control of eq. 16)."""
    ratio = "a_hat" in result.xc_names
    name = "a_hat" if ratio else "m_hat"
    fig, axes = grid(1, 1, title_of(result, "Estimate a_hat = (m / k_e)_hat" if ratio else "Mass estimate m_hat"),
                     width=8.0)
    line(axes[0], result.t, result.state(name), linewidth=1.2, label=name)
    truth = plant_mass(result)
    if truth is not None and (truth[1] is not None or not ratio):
        m, k_e = truth
        line(axes[0], result.t, m / k_e if ratio else m, "--", linewidth=1.0,
             label="m / k_e (true)" if ratio else "m (true)")
    axes[0].legend(loc="best", fontsize="small")
    finish(axes, result, ["m / k_e (s^2)" if ratio else "m (kg)"])
    return fig


def singularity_margin(result) -> Figure:
    """|det J| of the controller's model and the damping mu of J# = J^T (J J^T + mu^2 I)^-1 used
    near singular configurations (in m: it is added to the position rows' m^2 of J J^T; an angle's
    row takes the same number)."""
    fig, axes = grid(2, 1, title_of(result, "Distance to singular configurations"), width=8.0)
    mu = np.sqrt(np.maximum(result.signals["mu2"], 0))
    line(axes[0], result.t, np.abs(result.signals["det_J"]), linewidth=1.0)
    line(axes[1], result.t, mu, linewidth=1.0)
    note_if_constant(axes[1], mu, "mu")
    finish(axes, result, [f"|det J| ({det_J_unit(result)})", "damping mu (m)"])
    return fig


def task_figure_builders(result) -> dict:
    """{file name: builder} of the task-space figures that apply: path and errors (runs with x,
    x_d), the damping near singularities (det_J), contact force (f_e, f_d), the mass estimate."""
    builders = {}
    if result.x_e is not None:
        builders["task_path.png"] = lambda: task_path(result)
        builders["task_errors.png"] = lambda: task_errors(result)
    if "det_J" in result.signals and "mu2" in result.signals:
        builders["singularity.png"] = lambda: singularity_margin(result)
    if result.force_error is not None:
        builders["force.png"] = lambda: force_tracking(result)
    if "m_hat" in result.xc_names:
        builders["m_hat.png"] = lambda: mass_estimate(result)
    if "a_hat" in result.xc_names:
        builders["a_hat.png"] = lambda: mass_estimate(result)
    return builders


def task_figures_for(result) -> dict[str, Figure]:
    """The task-space figures that apply (task_figure_builders), built."""
    return {name: build() for name, build in task_figure_builders(result).items()}
