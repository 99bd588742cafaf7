"""Figures of a run (paper Figs. 2, 4-6, 10-14).  Every function returns a matplotlib Figure.
Joint space here; the estimates in rrarm.analysis.estimate_plots, task space and force in
rrarm.analysis.task_plots.  Every axis has a unit; a plant's padding axis (the mass-spring's second)
is left out; long periodic runs add zoomed windows and comparisons zoom into what they compare
(rrarm.analysis.windows).

The figures are built with matplotlib's object API (``matplotlib.figure.Figure``), not pyplot:
no backend is selected, nothing is registered with a GUI, nothing is ever shown, and saving a
PNG goes through the Agg canvas whatever backend a notebook or application has set.  So this
module works headless and never changes the caller's backend; a Figure it returns still
displays inline in Jupyter.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from rrarm.analysis import windows
from rrarm.analysis.commands import reference_input
from rrarm.analysis.estimate_plots import base_parameters, theta_hat  # noqa: F401  (plots.theta_hat, ...)
from rrarm.analysis.figure_layout import T_LABEL, events, finish, grid, line, place, title_of
from rrarm.analysis.figure_layout import zoom as zoom_to
from rrarm.analysis.metrics import theta_hat_of
from rrarm.analysis.run_robot import axes_of, joint_types_of, unit
from rrarm.analysis.task_plots import (  # noqa: F401  (plots.task_path, ...)
    force_tracking, mass_estimate, singularity_margin, task_errors, task_figure_builders, task_figures_for, task_path)

DPI = 120
# zlib level 3 instead of Pillow's 6: the six PNGs of MRAC's run encode in 0.15-0.20 s instead of
# 0.26-0.31 s (one process) and take 421 KiB instead of 360 KiB; the pixels are the same.
PNG = {"dpi": DPI, "format": "png", "pil_kwargs": {"compress_level": 3}}


def tracking_errors(result) -> Figure:
    """e_i and edot_i against t, one row per joint (paper Figs. 2, 6, 11); rad or m by joint type."""
    shown = axes_of(result)
    fig, axes = grid(len(shown), 2, title_of(result, "Tracking errors"))
    e, edot = result.e, result.edot
    labels = []
    for row, i in enumerate(shown):
        line(axes[2 * row], result.t, e[:, i], linewidth=1.0)
        line(axes[2 * row + 1], result.t, edot[:, i], linewidth=1.0)
        j = i + 1
        labels += [f"e{j} = q{j} - q_d{j} ({unit(result, i)})", f"edot{j} ({unit(result, i, 'qd')})"]
    finish(axes, result, labels, cols=2)
    return fig


def _joints_title(result, revolute: str, mixed: str) -> str:
    kinds = {joint_types_of(result)[i] for i in axes_of(result)}
    return title_of(result, revolute if kinds == {"revolute"} else mixed)


def joint_angles(result) -> Figure:
    """q_i against the desired q_d,i, one row per joint; a long periodic run adds its first and last
    periods beside the whole run (rrarm.analysis.windows), where q and q_d can be told apart."""
    shown = axes_of(result)
    zooms = windows.periodic_windows(result)
    cols = 1 + len(zooms)
    fig, axes = grid(len(shown), cols, _joints_title(result, "Joint angles", "Joint positions"),
                     width=8.0 if cols == 1 else 5.0, sharex=not zooms, titles=bool(zooms))
    q_d = result.desired["q_d"]
    for row, i in enumerate(shown):
        for col, window in enumerate([None, *zooms]):
            ax = axes[row * cols + col]
            if np.isfinite(q_d[:, i]).any():          # a force law that knows no k_e has no q_d
                line(ax, result.t, q_d[:, i], "k--", linewidth=1.0, label=f"q_d{i + 1}")
            line(ax, result.t, result.q[:, i], linewidth=1.2, label=f"q{i + 1}")
            if window is not None:
                zoom_to(ax, [(result.t, q_d[:, i]), (result.t, result.q[:, i])], window)
            if row == 0 and zooms:
                ax.set_title("whole run" if window is None else
                             f"{'first' if col == 1 else 'last'} {windows.ZOOM_PERIODS} periods, {windows.label(window)}",
                             fontsize="small")
            if col == 0:
                ax.legend(loc="upper right", fontsize="small")
    finish(axes, result, [f"q{i + 1} ({unit(result, i)})" for i in shown for _ in range(cols)], cols=cols)
    return fig


def torques(result) -> Figure:
    """Applied joint torques tau_i (a force, in N, at a prismatic joint), one panel per joint."""
    shown = axes_of(result)
    fig, axes = grid(len(shown), 1, _joints_title(result, "Joint torques", "Joint torques and forces"), width=8.0)
    for ax, i in zip(axes, shown):
        line(ax, result.t, result.tau[:, i], linewidth=1.0)
    finish(axes, result, [f"tau{i + 1} ({unit(result, i, 'tau')})" for i in shown])
    return fig


def reference_inputs(result) -> Figure:
    """The commands r_i into the reference model (paper Fig. 4) and, beside them, the model's
    output y_m,i = q_d,i that the controller tracks.  r drives W_m(s) = b_m / (s^2 + a_m1 s + a_m0),
    so it is in the joint's unit per s^2 (rad/s^2; eq. 24: r = 12.5 commands 0.5 rad)."""
    r = reference_input(result)
    if r is None:
        raise ValueError(f"run {result.name!r} has no reference-model input r (its reference is not a pulse train)")
    shown = axes_of(result)
    fig, axes = grid(len(shown), 2, title_of(result, "Reference-model inputs r and outputs q_d"))
    labels = []
    for row, i in enumerate(shown):
        line(axes[2 * row], result.t, r[:, i], color="C2", linewidth=1.2)
        line(axes[2 * row + 1], result.t, result.desired["q_d"][:, i], "k--", linewidth=1.0)
        labels += [f"r{i + 1} ({unit(result, i, 'qdd')})", f"q_d{i + 1} = y_m{i + 1} ({unit(result, i)})"]
    finish(axes, result, labels, cols=2)
    return fig


def compare_q1(results: dict, zoom=None, joint: int = 0) -> Figure:
    """q_j and e_j of several runs overlaid, the whole run and zoomed (paper Figs. 12-14) into the
    window ``zoom`` (default rrarm.analysis.windows.comparison_window: the compared switches, a
    payload event, or the end of the run, always inside it); q_d,j of the first run dashed black."""
    if not results:
        raise ValueError("compare_q1 needs at least one run")
    j = joint + 1
    first = next(iter(results.values()))
    window = windows.comparison_window(results) if zoom is None else windows.inside(zoom, first)
    fig = Figure(figsize=(12, 7.5))
    axes = fig.subplots(2, 2)
    place(fig, 2, 2, sharex=False, titles=True)
    fig.suptitle(f"Joint {j}: " + ", ".join(results))
    q_curves = [(first.t, first.desired["q_d"][:, joint])] + [(r.t, r.q[:, joint]) for r in results.values()]
    e_curves = [(r.t, r.e[:, joint]) for r in results.values()]
    u = unit(first, joint)
    for col, zoomed in enumerate((False, True)):
        ax_q, ax_e = axes[0, col], axes[1, col]
        line(ax_q, first.t, first.desired["q_d"][:, joint], "k--", linewidth=1.0, label=f"q_d{j}")
        for name, r in results.items():
            line(ax_q, r.t, r.q[:, joint], linewidth=1.2, label=name)
            line(ax_e, r.t, r.e[:, joint], linewidth=1.2, label=name)
        for ax, label in ((ax_q, f"q{j} ({u})"), (ax_e, f"e{j} ({u})")):
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            events(ax, first)
        ax_e.set_xlabel(T_LABEL)
        if zoomed:
            zoom_to(ax_q, q_curves, window)
            zoom_to(ax_e, e_curves, window)
            ax_q.set_title(f"zoom {windows.label(window)}", fontsize="small")
        else:
            ax_q.set_title("whole run", fontsize="small")
        ax_q.legend(loc="best", fontsize="small")
    return fig


def figure_builders(result) -> dict:
    """{file name: a function that builds the Figure} of the figures that apply to this run: joint
    angles and torques always, tracking errors when the run has a desired q_d; the reference-model
    inputs of a pulse-driven run; theta_hat and base parameters only when the controller has
    theta_hat states; the task-space and force figures.  Nothing is drawn until one is called."""
    builders = {}
    if np.isfinite(result.e[:, axes_of(result)]).any():     # not when the run has no q_d (force, k_e unknown)
        builders["tracking_errors.png"] = lambda: tracking_errors(result)
    builders.update({"joint_angles.png": lambda: joint_angles(result), "torques.png": lambda: torques(result)})
    if reference_input(result) is not None:
        builders["reference_inputs.png"] = lambda: reference_inputs(result)
    if theta_hat_of(result) is not None:
        builders["theta_hat.png"] = lambda: theta_hat(result)
        builders["base_parameters.png"] = lambda: base_parameters(result)
    builders.update(task_figure_builders(result))       # operational-space and force runs only
    return builders


def figures_for(result) -> dict[str, Figure]:
    """{file name: Figure} of the figures that apply to this run (figure_builders, all built)."""
    return {name: build() for name, build in figure_builders(result).items()}


def write_built(job) -> None:
    """Build one figure of a (path, builder) job and write its PNG (the unit of work of
    rrarm.analysis.parallel_save, in whichever process takes it).  The figure is only dropped, not
    cleared: it is no pyplot figure, nothing else refers to it, and Figure.clear() re-initialises
    every axes before it lets go of them (15 % of the CPU time of MRAC's six figures)."""
    path, build = job
    build().savefig(path, **PNG)


def save_figures(figs: dict, folder) -> list[Path]:
    """Write every Figure as folder/NAME (PNG, dpi 120; '.png' added when missing), on all cores
    (rrarm.analysis.parallel_save), then close them (clear, and release from pyplot if pyplot made
    them).  Returns the paths written."""
    from rrarm.analysis.parallel_save import png_path, save_in_parallel
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [(png_path(folder, name), fig) for name, fig in figs.items()]
    try:
        save_in_parallel(jobs, lambda job: job[1].savefig(job[0], **PNG))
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
