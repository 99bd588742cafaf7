"""The binned summary of a sweep (rrarm.sweep.binned) against an independent computation: per bin
the medians and, on the same point, how often one controller is below another; the statements
say when the order of the medians changes from one bin to another (a ranking that holds overall
but not at the heavy end is not reported as holding over the whole range).  And a small real
sweep: what rrarm-sweep prints and writes into summary.json follows from its own table."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from rrarm.sweep.binned import markdown, statements, summarise


def _table(x, values: dict, status=None) -> pd.DataFrame:
    """A table in rrarm-sweep's layout: points 0..n-1 with input x, one row per controller and point."""
    rows = []
    for label, v in values.items():
        for k, (xk, vk) in enumerate(zip(x, v)):
            rows.append({"run": len(rows), "point": k, "controller": label, "x": xk, "m": vk,
                         "status": "ok" if status is None else status.get((label, k), "ok")})
    return pd.DataFrame(rows)


def _independent(table, controllers, lo, hi, last):
    """Medians and paired counts of the points with lo <= x < hi (<= hi in the last bin), by
    hand: a dict point -> value per controller."""
    ok = table[(table.status == "ok") & np.isfinite(table.m)]
    by = {c: {int(r.point): r.m for r in ok[ok.controller == c].itertuples()} for c in controllers}
    xs = {int(r.point): r.x for r in table.itertuples()}
    inside = {p for p, x in xs.items() if lo <= x and (x <= hi if last else x < hi)}
    medians = {c: float(np.median([v for p, v in by[c].items() if p in inside])) for c in controllers}
    pairs = {}
    for i, a in enumerate(controllers):
        for b in controllers[i + 1:]:
            both = [p for p in inside if p in by[a] and p in by[b]]
            pairs[(a, b)] = (sum(by[b][p] < by[a][p] for p in both), len(both))
    return medians, pairs


def test_medians_and_paired_counts_against_a_count_by_hand():
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 5.0, 60)
    values = {"pid": 0.3 + 0.03 * x + rng.normal(0, 0.01, 60), "mrac": 0.016 + rng.normal(0, 0.002, 60),
              "hybrid": 0.012 + 0.001 * x + rng.normal(0, 0.002, 60)}
    values["mrac"][5] = np.nan                                       # a run without the metric
    table = _table(x, values, status={("hybrid", 7): "diverged"})
    edges = [0.0, 1.0, 2.5, 5.0]
    s = summarise(table, list(values), ["m"], "x", edges)
    bins = s["metrics"]["m"]["bins"]
    assert [b["label"] for b in bins] == ["[0, 1)", "[1, 2.5)", "[2.5, 5]"]
    for k, b in enumerate(bins):
        medians, pairs = _independent(table, list(values), edges[k], edges[k + 1], k == len(edges) - 2)
        assert {c: v["median"] for c, v in b["controllers"].items()} == pytest.approx(medians)
        assert {(p["a"], p["b"]): (p["b_below"], p["n"]) for p in b["pairs"]} == pairs
    total = s["metrics"]["m"]["all"]
    assert total["n_points"] == 60 and total["controllers"]["mrac"]["n"] == 59 and total["controllers"]["hybrid"]["n"] == 59
    assert sum(b["n_points"] for b in bins) == 60 and s["outside"] == 0


def test_an_order_that_changes_at_one_end_is_said_so():
    """Broken variant of "the ranking holds over the whole range": b below a overall and in the
    low bins, but not in the top bin -- the statements name the bin, and count it."""
    x = np.linspace(0.05, 4.95, 50)
    a = np.full(50, 0.0155)
    b = np.where(x < 4.0, 0.0120, 0.0164)                             # above 4: b's error is the larger
    s = summarise(_table(x, {"a": a, "b": b}), ["a", "b"], ["m"], "x", [0, 1, 2, 3, 4, 5])
    lines = statements(s)
    assert "the order changes: [0, 1) b < a; [1, 2) b < a; [2, 3) b < a; [3, 4) b < a; [4, 5] a < b" in lines[1]
    assert lines[2].strip() == ("b below a on 40 of 50 points ([0, 1) 10/10, [1, 2) 10/10, [2, 3) 10/10, "
                                "[3, 4) 10/10, [4, 5] 0/10)")
    same = summarise(_table(x, {"a": a, "b": np.full(50, 0.012)}), ["a", "b"], ["m"], "x", [0, 1, 2, 3, 4, 5])
    assert "the same order in every bin" in statements(same)[1]
    table = markdown(s, "m").splitlines()
    assert table[0] == "| x | points | a median | b median | b < a |"
    assert table[-2] == "| [4, 5] | 10 | 0.0155 | 0.0164 | 0/10 |" and table[-1] == "| all | 50 | 0.0155 | 0.012 | 40/50 |"


MC = """
name: binned
base: {scenarios}/compare.yaml
overrides:
  simulation.t_final: 2.0
  events: [{type: payload, time: 1.0, mass: 1.0}]
controllers: [pid, mrac, hybrid]
monte_carlo:
  seed: 5
  draws: 6
  vary:
    events[0].mass: {uniform: [0.5, 3.0]}
    plant.params.m2: {within_pct: 10}
metrics: [max_abs_e_settled, "joints[0].iae"]
binned: {input: "events[0].mass", edges: [0.5, 1.5, 3.0]}
chunk_runs: 3
"""


def test_what_rrarm_sweep_states_follows_from_its_table(tmp_path, sweep_file, cli, cluster):
    out = tmp_path / "out"
    code, stdout, err = cli(sweep_file(tmp_path, MC), "--out", out, "--scheduler", cluster, "--no-progress")
    assert code == 0, err
    table = pd.read_parquet(out / "table.parquet")
    written = json.loads((out / "summary.json").read_text())
    for metric in ("max_abs_e_settled", "joints[0].iae"):
        one = table.rename(columns={"events[0].mass": "x", metric: "m"})
        for k, b in enumerate(written["metrics"][metric]["bins"]):
            medians, pairs = _independent(one, ["pid", "mrac", "hybrid"], b["low"], b["high"], k == 1)
            assert {c: v["median"] for c, v in b["controllers"].items()} == pytest.approx(medians, rel=1e-12)
            assert {(p["a"], p["b"]): (p["b_below"], p["n"]) for p in b["pairs"]} == pairs
    assert written["statements"] == statements(written)
    for line in written["statements"]:
        assert line in stdout                                      # printed as written
    assert (out / "figures" / "binned.png").stat().st_size > 1000
    marker = json.loads((out / ".rrarm-run").read_text())
    assert "summary.json" in marker["files"] and "figures/binned.png" in marker["files"]


def test_binned_input_must_be_an_input(tmp_path, sweep_file, cli):
    text = MC.replace('binned: {input: "events[0].mass"', 'binned: {input: "plant.params.m1"')
    code, _, err = cli(sweep_file(tmp_path, text), "--dry-run")
    assert code == 2
    assert "binned.input: 'plant.params.m1' is not an input column of the table (the inputs are events[0].mass, " \
           "plant.params.m2)" in err
    code, _, err = cli(sweep_file(tmp_path, MC.replace("edges: [0.5, 1.5, 3.0]", "edges: [0.5, 0.5]")), "--dry-run")
    assert code == 2 and "binned.edges: " in err and "must increase strictly" in err
