"""Figures of an adaptive law's estimates (paper Figs. 5, 10): theta_hat against the plant's true
theta, and its base (identifiable) combinations, each with its unit (rrarm.analysis.units).

Up to MAX_PANELS parameters get a panel each.  More -- a spatial robot's 10 per link, 60 for the
PUMA 560 -- are grouped per link and unit (mass kg, first moments kg m, inertia kg m^2, friction),
one panel per group, each parameter in its own colour, the estimate solid and the truth dashed; and
their base combinations (36 for the PUMA) are shown as their relative errors."""
from __future__ import annotations

import math
import re

import numpy as np
from matplotlib.figure import Figure

from rrarm.analysis.figure_layout import T_LABEL, events, grid, line, title_of
from rrarm.analysis.metrics import arm_of, base_labels, base_of, theta_hat_of, theta_names, true_theta

MAX_PANELS = 12
GROUPS = {"kg": "mass", "kg m": "first moments", "kg m^2": "inertia"}


def _require_theta_hat(result) -> np.ndarray:
    hat = theta_hat_of(result)
    if hat is None:
        raise ValueError(f"run {result.name!r} has no theta_hat states (controller states: {result.xc_names})")
    return hat


def _model_robot(result):
    """The robot whose theta the estimates are of: the plant's, else rr (a linear plant's MRAC
    estimates rr's eq. 22, as rrarm.analysis.parameters.theta_names assumes)."""
    robot, _ = arm_of(result)
    if robot is None:
        from rrarm.model.spec_robot import load_cached
        robot = load_cached("rr")
    return robot


def _units(result, n: int, base: bool = False) -> list[str]:
    from rrarm.analysis.units import base_units, theta_units
    robot = _model_robot(result)
    if n not in (len(robot.theta_names), len(robot.theta_names) + robot.n):
        return ["unit unknown"] * n
    return base_units(robot, n) if base else theta_units(robot, n)


def _panels(result, est: np.ndarray, true: np.ndarray | None, labels: list[str], units: list[str], title: str,
            named: bool = False) -> Figure:
    """One panel per parameter: its estimate, and its truth dashed.  The y label is the name and
    the unit, or (``named``: long names such as a base combination's expression) the unit below
    the name as the panel's title."""
    n = est.shape[1]
    cols = 3 if n > 4 else 1
    rows = math.ceil(n / cols)
    fig, axes = grid(rows, cols, title, height=1.9, width=4.2 if cols > 1 else 8.0, titles=named)
    for k, ax in enumerate(axes):
        if k >= n:
            ax.set_visible(False)
            continue
        drawn, = line(ax, result.t, est[:, k], linewidth=1.2, label="estimate")
        if true is not None:
            line(ax, result.t, true[:, k], "--", color=drawn.get_color(), alpha=0.7, linewidth=1.0, label="true")
        if named:
            ax.set_title(labels[k], fontsize="small")
            ax.set_ylabel(f"({units[k]})", fontsize="small")
        else:
            ax.set_ylabel(f"{labels[k]} ({units[k]})", fontsize="small")
        ax.grid(True, alpha=0.3)
        events(ax, result)
    visible = [ax for k, ax in enumerate(axes) if k < n]
    for ax in visible[-cols:]:
        ax.set_xlabel(T_LABEL)
        ax.xaxis.set_tick_params(labelbottom=True)
    visible[0].legend(loc="best", fontsize="x-small")
    return fig


def _link(name: str) -> int:
    match = re.search(r"(\d+)$", name)
    return int(match.group(1)) if match else 0


def _grouped(result, est: np.ndarray, true: np.ndarray | None, names: list[str], units: list[str], title: str) -> Figure:
    """Rows = links, columns = kinds of parameter (the unit): every parameter of a group in one panel."""
    links = sorted({_link(nm) for nm in names})
    kinds = list(dict.fromkeys(units))
    fig, axes = grid(len(links), len(kinds), title + (" (estimates solid, true values dashed)" if true is not None else ""),
                     height=1.9, width=4.2)
    for r, link in enumerate(links):
        for c, kind in enumerate(kinds):
            ax = axes[r * len(kinds) + c]
            members = [k for k, nm in enumerate(names) if _link(nm) == link and units[k] == kind]
            if not members:
                ax.set_visible(False)
                continue
            for colour, k in enumerate(members):
                drawn, = line(ax, result.t, est[:, k], linewidth=1.1, color=f"C{colour % 10}", label=names[k])
                if true is not None:
                    line(ax, result.t, true[:, k], "--", color=drawn.get_color(), alpha=0.7, linewidth=0.9)
            ax.set_ylabel(f"link {link} {GROUPS.get(kind, 'friction' if 's' in kind else kind)} ({kind})", fontsize="small")
            ax.legend(loc="upper right", fontsize="xx-small", ncol=min(3, len(members)))
            ax.grid(True, alpha=0.3)
            events(ax, result)
    for ax in axes[-len(kinds):]:
        ax.set_xlabel(T_LABEL)
        ax.xaxis.set_tick_params(labelbottom=True)
    return fig


def theta_hat(result) -> Figure:
    """The estimates theta_hat against time (paper Figs. 5, 10: eq. 22's nine for rr), the true
    values of the plant, changing at events, dashed; grouped per link beyond MAX_PANELS."""
    hat = _require_theta_hat(result)
    n = hat.shape[1]
    true = true_theta(result, n)
    robot, _ = arm_of(result)
    names = theta_names(n, robot) if true is not None or robot is None else [f"theta{k + 1}" for k in range(n)]
    units = _units(result, n)
    paper = robot is None or robot.manifest.get("theta_kind") == "paper"     # rr's theta is eq. 22
    title = title_of(result, "Parameter estimates theta_hat" + (" (eq. 22)" if paper else ""))
    if n > MAX_PANELS:
        return _grouped(result, hat, true, names, units, title)
    return _panels(result, hat, true, names, units, title)


def base_parameters(result) -> Figure:
    """The base combinations of theta_hat (the identifiable parameters) against their true values,
    dashed, which change at events; beyond MAX_PANELS combinations, their relative errors."""
    hat = _require_theta_hat(result)
    n = hat.shape[1]
    true = true_theta(result, n)
    robot, params = arm_of(result)       # the run's robot: its base combinations at its geometry
    est = base_of(hat, robot, params)
    truth = None if true is None else base_of(true, robot, params)
    labels, units = base_labels(n, robot), _units(result, n, base=True)
    title = title_of(result, "Base parameters")
    if est.shape[1] <= MAX_PANELS or truth is None:
        return _panels(result, est, truth, labels, units, title, named=True)
    return _base_errors(result, est, truth, title)


def _base_errors(result, est: np.ndarray, truth: np.ndarray, title: str) -> Figure:
    """||theta_b_hat - theta_b|| / ||theta_b|| and each combination's |error| / ||theta_b|| (log)."""
    fig, axes = grid(2, 1, f"{title}: relative errors of the {est.shape[1]} combinations", width=8.0, titles=True)
    norm = np.linalg.norm(truth, axis=1)
    err = np.abs(est - truth) / norm[:, None]
    line(axes[0], result.t, np.maximum(np.linalg.norm(est - truth, axis=1) / norm, 1e-16), linewidth=1.2)
    for k in range(err.shape[1]):
        line(axes[1], result.t, np.maximum(err[:, k], 1e-16), linewidth=0.7, alpha=0.8)
    for ax, what in zip(axes, ("||theta_b_hat - theta_b|| / ||theta_b||",
                               "each combination k: |theta_b_hat,k - theta_b,k| / ||theta_b||")):
        ax.set_yscale("log")
        ax.set_title(what, fontsize="small")
        ax.set_ylabel("relative error (-)", fontsize="small")
        ax.grid(True, alpha=0.3)
        events(ax, result)
    axes[-1].set_xlabel(T_LABEL)
    return fig
