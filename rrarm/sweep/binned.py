"""A sweep's table summarised by one input cut into bins (the sweep file's `binned:`), and the
statements that follow from it -- what rrarm-sweep prints and writes into summary.json, so that
a ranking is stated per range of the input, never "over the whole range" on the strength of the
overall medians.

For each metric and bin [e_k, e_k+1) (the last bin closed) of the input x:

- per controller: n, the ok runs with a finite value whose point has x in the bin, and the
  median of their values;
- per pair of controllers (a, b), a before b in the sweep's order, on the points where both
  have a value: n, how often b's value is below a's (`b_below`), a's below b's (`a_below`) and
  ties -- the paired comparison of two controllers on the same draw or grid point;
- the order of the controllers by median, smallest first.

The same over all points (bin "all").  Points with x outside the edges are counted, not binned.
"Below" is neutral: for errors, IAE and torques it is "better", for other metrics it need not be.
"""
from __future__ import annotations

import itertools
import math

import numpy as np


def _fmt(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3g}"


def _bin_label(lo: float, hi: float, last: bool) -> str:
    return f"[{lo:g}, {hi:g}{']' if last else ')'}"


def _values(table, controllers, metric) -> dict:
    """{controller: {point: value}} of the ok runs with a finite value."""
    ok = table[(table["status"] == "ok")]
    out = {}
    for c in controllers:
        part = ok[ok["controller"] == c]
        v = part[metric].to_numpy(float)
        keep = np.isfinite(v)
        out[c] = dict(zip(part["point"].to_numpy()[keep].tolist(), v[keep].tolist()))
    return out


def _summary(values: dict, points: set, controllers) -> dict:
    per = {}
    for c in controllers:
        v = [values[c][p] for p in points if p in values[c]]
        per[c] = {"n": len(v), "median": float(np.median(v)) if v else None}
    pairs = []
    for a, b in itertools.combinations(controllers, 2):
        both = [p for p in points if p in values[a] and p in values[b]]
        va, vb = np.array([values[a][p] for p in both]), np.array([values[b][p] for p in both])
        pairs.append({"a": a, "b": b, "n": len(both), "b_below": int(np.sum(vb < va)),
                      "a_below": int(np.sum(va < vb)), "ties": int(np.sum(va == vb))})
    ranked = sorted((c for c in controllers if per[c]["median"] is not None), key=lambda c: per[c]["median"])
    return {"n_points": len(points), "controllers": per, "pairs": pairs, "order": ranked}


def summarise(table, controllers, metrics, input_column: str, edges) -> dict:
    """The binned summary (module docstring) as plain JSON."""
    x_of = table.drop_duplicates("point").set_index("point")[input_column]
    edges = [float(e) for e in edges]
    bins, outside = [], set(x_of.index)
    for k, (lo, hi) in enumerate(zip(edges, edges[1:])):
        last = k == len(edges) - 2
        inside = (x_of >= lo) & ((x_of <= hi) if last else (x_of < hi))
        points = set(x_of.index[inside].tolist())
        outside -= points
        bins.append({"label": _bin_label(lo, hi, last), "low": lo, "high": hi, "points": points})
    out = {"input": input_column, "edges": edges, "controllers": list(controllers),
           "outside": len(outside), "metrics": {}}
    every = set(x_of.index.tolist())
    for metric in metrics:
        values = _values(table, controllers, metric)
        out["metrics"][metric] = {
            "bins": [{"label": b["label"], "low": b["low"], "high": b["high"],
                      **_summary(values, b["points"], controllers)} for b in bins],
            "all": {"label": "all", **_summary(values, every, controllers)}}
    return out


def statements(summary: dict) -> list[str]:
    """The lines rrarm-sweep prints: per metric, the order of the medians per bin (and whether it
    is the same in every bin), and per pair how often the later controller is below the earlier
    on the same point, overall and per bin."""
    x = summary["input"]
    lines = [f"by {x} (bins {', '.join(b['label'] for b in next(iter(summary['metrics'].values()))['bins'])}"
             + (f"; {summary['outside']} points outside" if summary["outside"] else "") + "):"]
    for metric, m in summary["metrics"].items():
        orders = [" < ".join(b["order"]) for b in m["bins"] if b["n_points"]]
        same = len(set(orders)) == 1
        lines.append(f"  {metric}: medians in order {' < '.join(m['all']['order'])} overall; "
                     + ("the same order in every bin" if same else
                        "the order changes: " + "; ".join(f"{b['label']} {' < '.join(b['order'])}"
                                                           for b in m["bins"] if b["n_points"])))
        for k, pair in enumerate(m["all"]["pairs"]):
            per_bin = ", ".join(f"{b['label']} {b['pairs'][k]['b_below']}/{b['pairs'][k]['n']}"
                                for b in m["bins"] if b["pairs"][k]["n"])
            lines.append(f"    {pair['b']} below {pair['a']} on {pair['b_below']} of {pair['n']} points ({per_bin})")
    return lines


def markdown(summary: dict, metric: str, unit: str = "") -> str:
    """One metric's table: a row per bin (and 'all'): points, the median per controller, and per
    pair 'b < a' as count/n."""
    m = summary["metrics"][metric]
    controllers, pairs = summary["controllers"], m["all"]["pairs"]
    head = [f"{summary['input']}{unit}", "points", *(f"{c} median" for c in controllers),
            *(f"{p['b']} < {p['a']}" for p in pairs)]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for b in [*m["bins"], m["all"]]:
        cells = [b["label"], str(b["n_points"]), *(_fmt(b["controllers"][c]["median"]) for c in controllers),
                 *(f"{p['b_below']}/{p['n']}" for p in b["pairs"])]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)
