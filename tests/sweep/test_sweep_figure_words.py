"""The sweep figures name what they show in words with units (rrarm.sweep.metric_words): no metric path
as a title, a unit on every axis, `t (s)` as everywhere else.  The words and units are checked against
what the metrics are (rrarm.analysis.metrics' docstring), the figures on a small grid sweep."""
from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
import yaml

from rrarm.sweep import figures
from rrarm.sweep.metric_names import check_metric
from rrarm.sweep.metric_words import describe_input, describe_metric
from rrarm.sweep.plan import make_plan

UNIT = re.compile(r"\(([^()]+)\)\s*$")
PATH = re.compile(r"\w+(\.\w+)+|\w+\[\d+\]")


@pytest.mark.parametrize("metric, kinds, expected", [
    ("max_abs_e_settled", ("revolute", "revolute"), ("max |e| after settling", "rad")),
    ("max_abs_e_settled", ("revolute", "prismatic"), ("max |e| after settling", "rad or m")),
    ("joints[0].iae", ("revolute", "revolute"), ("IAE of e1", "rad s")),       # int |e| dt
    ("joints[1].ise", ("revolute", "prismatic"), ("ISE of e2", "m^2 s")),      # int e^2 dt
    ("joints[1].max_abs_tau", ("revolute", "prismatic"), ("max |tau2|", "N")),  # a force at a slide
    ("joints[0].rms_edot", ("revolute",), ("RMS of edot1", "rad/s")),
    ("segments[1].max_abs_e_settled", ("revolute", "revolute"), ("max |e| after settling, from event 1 on", "rad")),
    ("base_parameters.relative_error", (), ("base-parameter relative error", "-")),
    ("steps[2].overshoot_pct", ("revolute",), ("overshoot of step 3", "%")),
    ("force.max_abs_force_error", (), ("max |f_e - f_d|", "N")),
    ("segments[0].parameters_end.base_parameters.relative_error", (),
     ("base-parameter relative error, at the end of the segment from the start", "-")),
])
def test_metric_words_and_units(metric, kinds, expected):
    check_metric(metric)                       # a metric a sweep may name
    assert describe_metric(metric, kinds) == expected


def test_every_metric_of_the_shipped_sweeps_has_words_and_a_unit(paths_root):
    for path in sorted((paths_root / "scenarios").glob("sweep_*.yaml")):
        for metric in yaml.safe_load(path.read_text())["metrics"]:
            words, unit = describe_metric(metric, ("revolute", "revolute"))
            assert not PATH.search(words) and unit, (path.name, metric, words)


@pytest.mark.parametrize("column, expected", [
    ("controller.K_D", ("K_D", "N m s/rad")), ("controller.lam", ("lam", "1/s")),
    ("events[0].mass", ("payload mass", "kg")), ("plant.params.lc1", ("lc1", "m")), ("plant.params.I2", ("I2", "kg m^2")),
    ("plant.q0[1]", ("q0[1]", "rad")),
])
def test_input_words_and_units(column, expected):
    assert describe_input(column, ("revolute", "revolute")) == expected


@pytest.fixture(scope="module")
def grid_plan(tmp_path_factory, paths_root):
    folder = tmp_path_factory.mktemp("words")
    path = folder / "grid.yaml"
    path.write_text(f"""
name: words
base: {paths_root / 'scenarios' / 'adaptive.yaml'}
overrides: {{simulation.t_final: 5.0}}
grid:
  controller.K_D: [50.0, 100.0]
  controller.lam: [2.0, 5.0]
metrics: ["joints[0].iae", base_parameters.relative_error]
""")
    plan = make_plan(path)
    rng = np.random.default_rng(0)
    table = pd.DataFrame({"run": range(len(plan.runs)), "controller": [r.controller for r in plan.runs],
                          "status": "ok", **{m: rng.uniform(0.1, 1.0, len(plan.runs)) for m in plan.metrics},
                          **{c: [r.inputs[c] for r in plan.runs] for c in plan.input_columns}})
    return plan, table


def _texts(fig):
    return [fig._suptitle.get_text() if fig._suptitle else ""] + [ax.get_title() for ax in fig.axes]


def test_distributions_and_heatmap_have_words_and_units(grid_plan):
    plan, table = grid_plan
    for fig in (figures.distributions(plan, table), figures.heatmap(plan, table)):
        for text in _texts(fig):
            assert not PATH.search(text), text
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
                continue
            assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    heat = figures.heatmap(plan, table)
    assert heat.axes[0].get_xlabel() == "lam (1/s)" and heat.axes[0].get_ylabel() == "K_D (N m s/rad)"


def test_the_worst_run_figure_labels_time_as_everywhere(grid_plan):
    plan, table = grid_plan
    fig = figures.worst_run(plan, table)
    labels = [ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()]
    assert labels and set(labels) == {"t (s)"}
    assert all(UNIT.search(ax.get_ylabel()) for ax in fig.axes)
    assert "IAE of e1" in fig._suptitle.get_text() and "joints[0]" not in fig._suptitle.get_text()


def test_the_binned_figure_has_words_and_units(tmp_path, paths_root):
    """figures/binned.png: the binned input and each metric in words with units, no path in a title."""
    path = tmp_path / "binned.yaml"
    path.write_text(f"""
name: binned_words
base: {paths_root / 'scenarios' / 'compare.yaml'}
overrides:
  simulation.t_final: 2.0
  events: [{{type: payload, time: 1.0, mass: 1.0}}]
controllers: [pid, mrac]
monte_carlo:
  seed: 5
  draws: 8
  vary:
    events[0].mass: {{uniform: [0.5, 3.0]}}
metrics: ["segments[1].max_abs_e_settled", "joints[0].iae"]
binned: {{input: "events[0].mass", edges: [0.5, 1.5, 3.0]}}
""")
    plan = make_plan(path)
    rng = np.random.default_rng(1)
    table = pd.DataFrame({"run": range(len(plan.runs)), "point": [r.point for r in plan.runs],
                          "controller": [r.controller for r in plan.runs],
                          "status": "ok", **{m: rng.uniform(0.1, 1.0, len(plan.runs)) for m in plan.metrics},
                          **{c: [r.inputs[c] for r in plan.runs] for c in plan.input_columns}})
    fig = figures.binned(plan, table, figures.summary_of(plan, table))
    for text in _texts(fig):
        assert not PATH.search(text), text
    for ax in fig.axes:
        assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    assert {ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()} == {"payload mass (kg)"}
    assert fig.axes[0].get_ylabel().replace("\n", " ") == "max |e| after settling, from event 1 on (rad)"
