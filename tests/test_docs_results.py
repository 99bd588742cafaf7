"""README's table "The paper's experiments, reproduced" is what the scenario files give at their full
horizon: every row's IAE per joint, max |e| after settling (metrics.json's max_abs_e_settled, from
settled_from on) and the final base-parameter error, at the digits printed, and the expect column.
The compiled loops are cached, so the whole table costs a few seconds of compiled runs."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import rrarm
from rrarm.analysis.expect import check_expect
from rrarm.analysis.run_robot import axes_of, unit
from rrarm.scenario.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
TITLE = "### The paper's experiments, reproduced"


def table_rows(text: str) -> list[list[str]]:
    """The cells of the table that follows TITLE (header and rule skipped)."""
    section = text.split(TITLE, 1)[1]
    lines = [ln for ln in section.splitlines() if ln.startswith("|")]
    rows, started = [], False
    for ln in section.splitlines():
        if ln.startswith("|"):
            started = True
            rows.append([c.strip() for c in ln.strip("|").split("|")])
        elif started:
            break
    assert lines and rows[1][0].startswith("--"), "the table's header rule is missing"
    return rows[2:]


def shown(value, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def with_unit(value, unit: str) -> str:
    """A number of the table with the unit its cell states ("" for the header's rad); "-" for none."""
    return shown(value, 3) + (unit if value is not None else "")


ROWS = table_rows((ROOT / "README.md").read_text())


def test_the_table_has_every_paper_scenario():
    names = {re.fullmatch(r"`(\w+)\.yaml`", r[0]).group(1) for r in ROWS}
    assert {"pd", "computed_torque", "adaptive", "mrac", "pid", "hybrid", "compare", "payload", "force"} <= names


@pytest.fixture(scope="module")
def runs():
    cache = {}

    def run(name):
        if name not in cache:
            scenario = rrarm.load_scenario(ROOT / "scenarios" / f"{name}.yaml")
            cache[name] = scenario, run_scenario(scenario)
        return cache[name]
    return run


@pytest.mark.parametrize("row", ROWS, ids=[f"{r[0].strip('`')}-{r[1]}" for r in ROWS])
def test_row_is_the_full_run(row, runs):
    name = re.fullmatch(r"`(\w+)\.yaml`", row[0]).group(1)
    scenario, results = runs(name)
    label = "controller" if scenario.controller is not None else row[1]
    result = results[label]
    m = result.metrics()
    base = m.get("base_parameters", {}).get("relative_error")
    # A metre axis says so in its cells (the header's units are rad); a plant's padding axis is no
    # joint of the metrics, so its column is "-".
    joints, units = m["joints"], [unit(result, j) for j in axes_of(result)]
    iae = [with_unit(joints[i]["iae"], "" if units[i] == "rad" else f" {units[i]} s") if i < len(joints) else "-"
           for i in (0, 1)]
    got = [*iae, with_unit(m["max_abs_e_settled"], " m" if set(units) == {"m"} else ""), shown(base, 2)]
    checks = [c for c in check_expect(scenario.expect.bounds_for(label), result) if c.ok is not None]
    assert row[2:6] == got, f"{name}.yaml [{row[1]}]: README {row[2:6]}, the run {got}"
    assert row[6] == ("ok" if checks and all(c.ok for c in checks) else "FAIL")


def test_a_changed_number_is_caught():
    rows = table_rows(f"{TITLE}\n\n| a | b | c |\n|---|--:|--:|\n| `pd.yaml` | pd | 0.26 |\n\nafter\n| x |\n")
    assert rows == [["`pd.yaml`", "pd", "0.26"]]
    assert shown(0.26049, 3) == "0.26" != shown(0.2649, 3)


def test_the_settled_windows_the_text_states(runs):
    """The sentence above the table: where the force profiles' last steps are and where their settled
    numbers start (metrics' settled_from)."""
    text = " ".join((ROOT / "README.md").read_text().split())
    m = re.search(r"f_d steps at (\S+) s in `force\.yaml` and at (\S+) s in `force_wall\.yaml`, so theirs "
                  r"start at (\S+) s and (\S+) s", text)
    assert m, "the sentence on the settled window is gone"
    for name, step, start in (("force", m.group(1), m.group(3)), ("force_wall", m.group(2), m.group(4))):
        scenario, results = runs(name)
        metrics = results["controller"].metrics()
        assert scenario.build_reference().desired_steps()[-1] == pytest.approx(float(step))
        assert metrics["settled_from"] == pytest.approx(float(start))
