"""The sweep numbers of README.md and docs/sweeps.md rest on the tables kept in docs/data/
(docs/sweeps.md, "Numbers in the docs"): every sweep-report block is what rrarm.sweep.report
makes of them, the tables are the shipped sweep files' plans (the same runs and inputs, bit for
bit), and the statements the docs make in words follow from the tables -- counted here with
pandas, independently of rrarm.sweep.binned."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rrarm.sweep.report import read_table, regenerate

ROOT = Path(__file__).resolve().parents[2]
PAYLOAD = ROOT / "docs" / "data" / "sweep_payload.csv"
GAINS = ROOT / "docs" / "data" / "sweep_gains.csv"
AFTER, WHOLE, IAE = "segments[1].max_abs_e_settled", "max_abs_e_settled", "joints[0].iae"
EDGES = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]


@pytest.mark.parametrize("doc", ["README.md", "docs/sweeps.md"])
def test_the_blocks_are_what_the_tables_give(doc):
    path = ROOT / doc
    text = path.read_text()
    assert "<!-- sweep-report " in text
    assert regenerate(text, path.parent) == text, f"{doc} is out of date: python -m rrarm.sweep.report {doc}"


@pytest.mark.parametrize("sweep, table", [("sweep_payload.yaml", PAYLOAD), ("sweep_gains.yaml", GAINS)])
def test_the_tables_are_the_shipped_sweeps(sweep, table):
    from rrarm.sweep.plan import make_plan
    plan = make_plan(ROOT / "scenarios" / sweep)
    t = read_table(table)
    assert t["run"].tolist() == [r.run for r in plan.runs]
    assert t["point"].tolist() == [r.point for r in plan.runs]
    assert t["controller"].tolist() == [r.controller for r in plan.runs]
    for column in plan.input_columns:
        np.testing.assert_array_equal(t[column].to_numpy(float), [r.inputs[column] for r in plan.runs])
    assert list(t.columns) == ["run", "point", "controller", *plan.input_columns, *plan.metrics, "status",
                               "diverged_at", "reason"]


def _wide(metric: str) -> pd.DataFrame:
    """One row per draw: the payload and each controller's value (ok runs)."""
    t = read_table(PAYLOAD)
    assert (t["status"] == "ok").all()
    wide = t.pivot(index="point", columns="controller", values=metric)
    wide["mass"] = t.drop_duplicates("point").set_index("point")["events[0].mass"]
    wide["bin"] = np.minimum(np.searchsorted(EDGES, wide["mass"], side="right") - 1, len(EDGES) - 2)
    return wide


def test_what_the_docs_say_about_the_payload_sweep():
    # PID's error is the largest on every draw, for every metric, and grows with the payload
    for metric in (AFTER, WHOLE, IAE):
        w = _wide(metric)
        assert (w["pid"] > w[["mrac", "hybrid"]].max(axis=1)).all()
        assert np.all(np.diff(w.groupby("bin")["pid"].median().to_numpy()) > 0)
    # IAE and the whole-run error: the hybrid below MRAC on every draw
    for metric in (WHOLE, IAE):
        w = _wide(metric)
        assert (w["hybrid"] < w["mrac"]).all()
    # after the grasp: below 3 kg on every draw, 3-4 kg about half, above 4 kg almost none
    w = _wide(AFTER)
    share = (w["hybrid"] < w["mrac"]).groupby(w["bin"]).mean()
    assert (share[[0, 1, 2]] == 1.0).all()
    assert 0.3 <= share[3] <= 0.7
    assert share[4] <= 0.1
    top = w[w["bin"] == 4]
    assert top["mrac"].median() < top["hybrid"].median()
    # ... and rrarm-sweep says so
    from rrarm.sweep.binned import statements, summarise
    t = read_table(PAYLOAD)
    lines = statements(summarise(t, ["pid", "mrac", "hybrid"], [AFTER, WHOLE, IAE], "events[0].mass", EDGES))
    said = {line.split(":", 1)[0].strip(): line for line in lines if not line.startswith("    ")}
    assert "the order changes" in said[AFTER]
    assert "the same order in every bin" in said[WHOLE] and "the same order in every bin" in said[IAE]
    # the adaptive laws pay in peak torque on joint 1 (medians)
    tau = _wide("joints[0].max_abs_tau")
    assert tau["pid"].median() < tau["mrac"].median() < tau["hybrid"].median()


def test_what_the_docs_say_about_the_gains_sweep():
    t = read_table(GAINS)
    assert t["status"].tolist().count("diverged") == 1 and (t["status"].isin(["ok", "diverged"])).all()
    bad = t[t["status"] == "diverged"].iloc[0]
    assert (bad["controller.K_D"], bad["controller.lam"]) == (10.0, 10.0)
    ok = t[t["status"] == "ok"]
    for _, row in ok.groupby("controller.K_D"):
        e = row.sort_values("controller.lam")[WHOLE].to_numpy()
        assert np.all(np.diff(e) < 0)                                 # falls with lambda
