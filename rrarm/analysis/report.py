"""The outputs of one scenario run: timeseries.csv, metrics.json, figures, and the terminal table."""
from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from rrarm.analysis.csv_text import write_csv
from rrarm.analysis.expect import check_expect
from rrarm.analysis.expect import verdict as verdict_of
from rrarm.analysis.metrics import plain_json


def comparison_switches(switches: dict, t_final: float) -> tuple:
    """The two switches compared in paper VII.C: r1's at 200 s and r2's at 210 s when the
    references have them, otherwise r1's first switch after mid-run and r2's next one."""
    paper = (200.0, 210.0)
    r1, r2 = switches.get(0, []), switches.get(1, [])
    if paper[0] in r1 and paper[1] in r2:
        return paper
    first = next((s for s in r1 if s >= t_final / 2), None)
    second = next((s for s in r2 if first is not None and first < s < t_final), None)
    # Without such a pair (a short run), the paper's times: windows past the end report None.
    return (first, second) if second is not None else paper


def build_report(scenario, results: dict) -> dict:
    from rrarm.analysis.comparison import ROLES, roles_of
    from rrarm.analysis.metrics import compare, metrics, paper_claims, switch_times_of
    reference = scenario.reference.build()
    switches = switch_times_of(reference, scenario.simulation.t_final)
    report = {"scenario": scenario.name, "description": scenario.description, "controllers": {}, "expect": {}}
    for label, result in results.items():
        report["controllers"][label] = metrics(result, switch_times=switches)
        checks = check_expect(scenario.expect.bounds_for(label), result)
        # The key of the bound in the scenario file: expect.<field>, or the controller's own block.
        block = f"expect.controllers.{label}" if label in scenario.expect.controllers else "expect"
        report["expect"][label] = [dict(name=c.name, value=c.value, bound=c.bound, ok=c.ok, field=f"{block}.{c.field}")
                                   for c in checks]
    if len(results) > 1 and switches:          # a pulse command: the switches of paper VII.C
        cmp = compare(results, switches=comparison_switches(switches, scenario.simulation.t_final))
        report["comparison"] = cmp
        roles = roles_of({label: spec.type for label, spec in scenario.controllers_spec().items()})
        if set(roles) == set(ROLES):           # PID, MRAC and the hybrid among the runs
            report["paper_claims"] = paper_claims(cmp, **roles)
    return plain_json(report)


def write_outputs(scenario, results: dict, folder: Path, figures: bool = True, meanwhile=None,
                  workers=None) -> dict:
    """timeseries.csv, metrics.json and the PNG figures (unless figures=False) into folder; returns
    the report of metrics.json.  The GIF of --animate: rrarm.analysis.animation.write_animations.

    All at once: the figures are built and written by forked children from the start
    (rrarm.analysis.parallel_save; forked before any thread exists), while the parent formats
    timeseries.csv on a thread (in C, without Python's lock) and computes the metrics, then joins
    in on the figures that are left.  ``meanwhile(report)``, when given, is called as soon as the
    report is complete, while timeseries.csv is still being formatted (rrarm-sim renders its
    summary table there: 0.03-0.06 s that would otherwise follow the CSV).  ``workers``: a
    rrarm.analysis.figure_workers.FigureWorkers forked before the run, which draw the figures
    instead of children forked here (figures=True)."""
    from concurrent.futures import ThreadPoolExecutor

    from rrarm.analysis.parallel_save import in_parallel
    if figures and workers is not None:
        workers.draw(results)
        jobs, write = [], None
    else:
        jobs, write = _figure_jobs(results, folder) if figures else ([], None)
    with in_parallel(jobs, write) as work:
        with ThreadPoolExecutor(1) as pool:
            csv = pool.submit(write_timeseries, results, folder / "timeseries.csv")
            report = build_report(scenario, results)
            (folder / "metrics.json").write_text(json.dumps(report, indent=2) + "\n")
            if meanwhile is not None:
                meanwhile(report)
            work()
            if figures and workers is not None:
                workers.finish(results)
            csv.result()                     # raises what the writer raised (a full disk: OSError)
    return report


def _figure_jobs(results: dict, folder: Path) -> tuple[list, object]:
    """([(path, builder)], the function that does one) of every run's figures (prefixed `label_`
    when several are compared) and the comparison of the runs."""
    from rrarm.analysis.parallel_save import png_path
    from rrarm.analysis.plots import compare_q1, figure_builders, write_built
    builders = {}
    for label, result in results.items():
        prefix = "" if len(results) == 1 else f"{label}_"
        builders.update({prefix + name: build for name, build in figure_builders(result).items()})
    if len(results) > 1:
        builders["compare_q1.png"] = lambda: compare_q1(results)
    folder.mkdir(parents=True, exist_ok=True)
    return [(png_path(folder, name), build) for name, build in builders.items()], write_built


def write_timeseries(results: dict, path: Path) -> None:
    """timeseries.csv: column t, the command r1..rn of a pulse-driven run (paper Fig. 4; one set,
    the compared runs share their reference), then the named columns of each run (prefixed
    `label.` when a scenario compares several controllers on the same time grid)."""
    from rrarm.analysis.commands import reference_input
    runs = list(results.items())
    header, data = ["t"], [runs[0][1].t]
    r = reference_input(runs[0][1])
    if r is not None:
        header += [f"r{i + 1}" for i in range(r.shape[1])]
        data += list(r.T)
    for label, result in runs:
        for name, values in result.columns().items():
            if name == "t":
                continue
            header.append(name if len(runs) == 1 else f"{label}.{name}")
            data.append(values)
    # np.savetxt's "%.10g" text, formatted in C (rrarm.analysis.csv_text): ~10x faster for a 400 s run.
    write_csv(path, header, np.column_stack(data))


def summary(scenario, report: dict) -> str:
    """A plain-text table of the headline numbers, the expect checks and the paper's claims.
    Text from the scenario file (description, controller labels) goes into the rich table as
    Text objects, never as markup: a description holding "[/bold]" would raise MarkupError, and
    one holding "[s]" would lose those characters."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text
    table = Table(title=Text(f"{scenario.name}: {scenario.description}"))
    # One IAE column per joint, as many as the run with the most joints has.
    n = max((len(m.get("joints", [])) for m in report["controllers"].values()), default=0)
    for col in ("controller", *(f"IAE e{i + 1}" for i in range(n)), "max|e| settled", "base-param rel. error",
                "expect"):
        table.add_column(col, justify="right" if col != "controller" else "left")
    for label, m in report["controllers"].items():
        joints = m.get("joints", [])
        joints = joints + [{}] * (n - len(joints))
        checks = report["expect"].get(label, [])
        applicable = [c for c in checks if c["ok"] is not None]     # n/a: the run ends before the window
        verdict = "-" if not applicable else ("ok" if all(c["ok"] for c in applicable) else "FAIL")
        shown = scenario.controller.type if label == "controller" else label
        table.add_row(Text(shown), *(_fmt(j.get("iae")) for j in joints),
                      _fmt(m.get("max_abs_e_settled")), _fmt(m.get("base_parameters", {}).get("relative_error")),
                      verdict)
    # Plain text: no markup, emoji codes or highlighting to parse in the cells (export_text drops
    # styles anyway, and the scenario's own text is in Text objects).
    console = Console(width=110, record=True, file=io.StringIO(), markup=False, emoji=False, highlight=False)
    console.print(table)
    lines = [console.export_text()]
    for label, checks in report["expect"].items():
        for c in checks:
            lines.append(f"  [{label}] {verdict_of(c['ok'])} {c['name']} = {_fmt(c['value'])} (bound {_fmt(c['bound'])})")
    settled = {label: settled_text(m) for label, m in report["controllers"].items()}
    if len(set(settled.values())) == 1:                 # the same window for every controller: one line
        lines.append(f"  {next(iter(settled.values()))}")
    else:
        lines += [f"  [{label}] {text}" for label, text in settled.items()]
    for label, m in report["controllers"].items():      # operational-space and force runs
        since = f"from {_fmt(m.get('settled_from'))} s"
        if "task_space" in m:
            lines.append(f"  [{label}] task space: max |x - x_d| {since} = {_fmt(m['task_space']['max_abs_x_e_settled'])} m")
        if "force" in m:
            lines.append(f"  [{label}] force: max |f_e - f_d| {since} = {_fmt(m['force']['max_abs_force_error_settled'])} N, "
                         f"final f_e = {_fmt(m['force']['final_force'])} N (f_d {_fmt(m['force']['final_desired_force'])} N)")
        if "mass_estimate" in m:
            e = m["mass_estimate"]
            lines.append(f"  [{label}] mass estimate: m_hat = {_fmt(e['final'])} kg (m = {_fmt(e['true'])} kg)")
        if "singularity" in m:
            g = m["singularity"]
            lines.append(f"  [{label}] singularity: min |det J| = {_fmt(g['min_abs_det_J'])} at t = "
                         f"{_fmt(g['min_abs_det_J_time'])} s, damped for {_fmt(g['damped_time'])} s (max mu {_fmt(g['max_mu'])})")
    if "comparison" in report:
        from rrarm.analysis.metrics import comparison_rows, format_table
        lines += ["", "Comparison of paper VII.C (joint 1):", format_table(comparison_rows(report["comparison"])), ""]
    for claim in report.get("paper_claims", []):
        lines.append(f"  paper: {claim['claim']}: {'confirmed' if claim['confirmed'] else 'NOT confirmed'} ({claim['evidence']})")
    return "\n".join(lines)


def failed_expectations(report: dict, source) -> list[str]:
    """One line per expectation the run failed (rrarm-sim --check): the scenario file, the bound's
    key in it, the controller when several are compared, the measured value and the bound.  A
    bound whose window starts after the run's end is not applicable, not failed."""
    lines = []
    several = len(report["expect"]) > 1
    for label, checks in report["expect"].items():
        for c in checks:
            if c["ok"] is False:
                who = f" [{label}]" if several else ""
                value = "not measured (the run lacks the signal)" if c["value"] is None else _fmt(c["value"])
                lines.append(f"check failed: {source}: {c['field']}{who}: {c['name']} = {value}, bound {_fmt(c['bound'])}")
    return lines


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def settled_text(m: dict) -> str:
    """What the "settled" numbers of one run measure: from when (metrics' settled_from)."""
    window, start = _fmt(m.get("settle_window")), m.get("settled_from")
    if start is None:
        return f"settled: no samples ({window} s after the desired signal's last step is past the end)"
    return f"settled = from t = {_fmt(start)} s ({window} s after the start or the desired signal's last step)"
