"""Summary figures of a sweep (matplotlib, Agg): the metrics' distributions per controller (box
plots), a heat map of the first metric over a 2-D grid, the medians per bin of a binned input, and
the trajectories of the worst run -- re-simulated here in the parent, since the workers send back
metrics only.  Metrics and inputs are named in words with their units (rrarm.sweep.metric_words),
not by their paths."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np

from rrarm.sweep.folder import atomic_write
from rrarm.sweep.metric_words import describe_input, describe_metric
from rrarm.sweep.table import summary_of, worst


def _heat(plan) -> bool:
    return plan.kind == "grid" and len(plan.axes) == 2 and len(plan.input_columns) == 2


def figure_names(plan) -> list:
    return ["distributions.png", *(["heatmap.png"] if _heat(plan) else []),
            *(["binned.png"] if plan.binned is not None else []), "worst_run.png"]


def joint_types(plan) -> tuple:
    """The joint types of the sweep's robot (for the units of joint metrics)."""
    from rrarm.scenario.schema import parse_scenario
    try:
        return tuple(parse_scenario(plan.runs[0].scenario, str(plan.base_path)).robot_model().joint_types)
    except Exception:        # noqa: BLE001 -- a figure's units are not worth a failed sweep
        return ()


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def distributions(plan, table):
    plt = _pyplot()
    n = len(plan.metrics)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.5 * cols, 3.6 * rows), squeeze=False)
    ok = table[table["status"] == "ok"]
    kinds = joint_types(plan)
    for ax, metric in zip(axes.flat, plan.metrics):
        data = [ok.loc[ok["controller"] == c, metric].dropna().to_numpy() for c in plan.controllers]
        shown = [d if len(d) else np.array([np.nan]) for d in data]
        ax.boxplot(shown, tick_labels=list(plan.controllers), showfliers=True)
        words, unit = describe_metric(metric, kinds)
        ax.set_title(words, fontsize=9)
        ax.set_ylabel(f"({unit})", fontsize=9)
        ax.grid(True, alpha=0.3)
        if all(len(d) and np.nanmin(d) > 0 for d in data) and max(np.nanmax(d) for d in data) > 20 * min(
                np.nanmin(d) for d in data):
            ax.set_yscale("log")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(f"{plan.name}: {len(ok)} of {len(table)} runs ok", fontsize=10)
    fig.tight_layout()
    return fig


def heatmap(plan, table):
    plt = _pyplot()
    (xa, xs), (ya, ys) = plan.axes[1], plan.axes[0]
    metric = plan.metrics[0]
    kinds = joint_types(plan)
    words, unit = describe_metric(metric, kinds)
    (xw, xu), (yw, yu) = describe_input(xa, kinds), describe_input(ya, kinds)
    fig, axes = plt.subplots(1, len(plan.controllers), figsize=(5 * len(plan.controllers), 4), squeeze=False)
    for ax, label in zip(axes.flat, plan.controllers):
        part = table[table["controller"] == label]
        values = part[metric].where(part["status"] == "ok")
        grid = values.to_numpy().reshape(len(ys), len(xs))     # plan order: the last axis fastest
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], fontsize=8)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=8)
        ax.set_xlabel(f"{xw} ({xu})")
        ax.set_ylabel(f"{yw} ({yu})")
        ax.set_title(f"{label}: {words} (blank: run not ok)", fontsize=9)
        fig.colorbar(im, ax=ax, label=f"{words} ({unit})")
    fig.tight_layout()
    return fig


def binned(plan, table, summary: dict):
    """Per metric (a row each): the metric against the binned input, one colour per controller
    (every ok run a dot, the bins' medians a line), and beside it, per pair of controllers, the
    share of the bin's points on which the later one is below the earlier (rrarm.sweep.binned)."""
    plt = _pyplot()
    x_name, metrics = summary["input"], plan.metrics
    fig, axes = plt.subplots(len(metrics), 2, figsize=(11, 2.8 * len(metrics)), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 2]})
    ok = table[table["status"] == "ok"]
    kinds = joint_types(plan)
    x_words, x_unit = describe_input(x_name, kinds)
    for row, metric in zip(axes, metrics):
        m = summary["metrics"][metric]
        words, unit = describe_metric(metric, kinds)
        centers = [(b["low"] + b["high"]) / 2 for b in m["bins"]]
        for k, c in enumerate(plan.controllers):
            part = ok[ok["controller"] == c]
            row[0].plot(part[x_name], part[metric], ".", color=f"C{k}", alpha=0.35, markersize=3)
            medians = [b["controllers"][c]["median"] for b in m["bins"]]
            row[0].plot(centers, [np.nan if v is None else v for v in medians], "o-", color=f"C{k}", label=c)
        values = ok[metric].to_numpy(float)
        values = values[np.isfinite(values)]
        if len(values) and values.min() > 0 and values.max() > 20 * values.min():
            row[0].set_yscale("log")
        row[0].set_ylabel("\n".join(textwrap.wrap(f"{words} ({unit})", 30)), fontsize=8)
        for k, pair in enumerate(m["all"]["pairs"]):
            share = [b["pairs"][k]["b_below"] / b["pairs"][k]["n"] if b["pairs"][k]["n"] else np.nan for b in m["bins"]]
            row[1].plot(centers, share, "s^vDo"[k % 5] + "-", markersize=9 - 2 * (k % 4), color=f"C{k + 3}",
                        label=f"{pair['b']} < {pair['a']}")
        row[1].set_ylim(-0.05, 1.05)
        row[1].axhline(0.5, color="k", linewidth=0.6, alpha=0.4)
        row[1].set_ylabel("share of points (-)", fontsize=8)
        for ax in row:
            ax.set_xticks([b["low"] for b in m["bins"]] + [m["bins"][-1]["high"]])
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].legend(fontsize=8)
    axes[0, 0].set_title(f"{plan.name}: medians per bin of {x_words} (dots: the runs)", fontsize=9)
    axes[0, 1].set_title("on the same point: how often one controller is below another", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel(f"{x_words} ({x_unit})")
    fig.tight_layout()
    return fig


def worst_run(plan, table):
    """q vs q_d and tau of the run with the largest first metric (None when no run is ok)."""
    row, metric = worst(plan, table)
    if row is None:
        return None
    import rrarm.analysis  # noqa: F401 -- SimResult.metrics()
    from rrarm.scenario.runner import simulate
    from rrarm.scenario.schema import parse_scenario
    run = plan.runs[int(row["run"])]
    result = simulate(parse_scenario(run.scenario, str(plan.base_path)))
    from rrarm.analysis.figure_layout import T_LABEL
    from rrarm.analysis.run_robot import unit
    plt = _pyplot()
    n = result.q.shape[1]
    fig, axes = plt.subplots(2, n, figsize=(5 * n, 6), squeeze=False, sharex=True)
    for i in range(n):
        axes[0, i].plot(result.t, result.q[:, i], label=f"q{i + 1}")
        axes[0, i].plot(result.t, result.desired["q_d"][:, i], "--", label=f"q_d{i + 1}")
        axes[0, i].set_ylabel(f"q{i + 1} ({unit(result, i)})")
        axes[0, i].legend(fontsize=8)
        axes[1, i].plot(result.t, result.tau[:, i], color="C2", label=f"tau{i + 1}")
        axes[1, i].set_ylabel(f"tau{i + 1} ({unit(result, i, 'tau')})")
        axes[1, i].set_xlabel(T_LABEL)
        axes[1, i].legend(fontsize=8)
        for ax in axes[:, i]:
            ax.grid(True, alpha=0.3)
    kinds = joint_types(plan)
    words, metric_unit = describe_metric(metric, kinds)
    inputs = ", ".join(f"{w} = {v:.4g} {u}" for w, u, v in
                       ((*describe_input(k, kinds), v) for k, v in run.inputs.items()))
    title = f"worst run {run.run} ({run.controller}): {words} = {row[metric]:.4g} {metric_unit}; {inputs}"
    fig.suptitle("\n".join(textwrap.wrap(title, 60 * n)), fontsize=9)
    fig.tight_layout()
    return fig


def write_figures(plan, table, folder: Path) -> list:
    """The figures into folder/figures/ (each written atomically); their names."""
    plt = _pyplot()
    out = folder / "figures"
    out.mkdir(exist_ok=True)
    made = {"distributions.png": distributions(plan, table)}
    if _heat(plan):
        made["heatmap.png"] = heatmap(plan, table)
    if plan.binned is not None:
        made["binned.png"] = binned(plan, table, summary_of(plan, table))
    fig = worst_run(plan, table)
    if fig is not None:
        made["worst_run.png"] = fig
    for name, fig in made.items():
        atomic_write(out / name, lambda p: fig.savefig(p, dpi=110, format="png"))
        plt.close(fig)
    return list(made)
