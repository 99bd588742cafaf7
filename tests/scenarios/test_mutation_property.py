"""Property: random mutations of the shipped scenario files never make rrarm-sim print a
traceback or leave output behind on failure.

Each example takes a shipped scenario (its horizon first cut to a few samples, so a valid
mutation runs in milliseconds), changes one value somewhere in it (a number to an absurd one, a
string, a list, a deep nesting, rich markup, a deleted or unknown key, ...), writes it as YAML
and runs ``rrarm.cli.sim.main`` in-process.  Whatever the mutation: the exit code is 0, 2 or 3; an
exception escaping main() is a failure; on 2 there is exactly one 'error:' line; on 2 and 3 the
output folder does not exist and nothing (no hidden temporary folder) is left beside it.

The closed loop runs uncompiled (CC points nowhere), so a mutated gain costs no C build; the
examples are derandomized, so CI sees the same ones every run.
"""
from __future__ import annotations

import contextlib
import io
import math
import tempfile
from pathlib import Path

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from tests.mutations import KINDS, mutate, paths_of  # noqa: E402

from rrarm.cli.sim import main  # noqa: E402

SCENARIOS = sorted(p for p in (Path(__file__).resolve().parents[2] / "scenarios").glob("*.yaml")
                   if not p.name.startswith("sweep_"))      # sweep files are rrarm-sweep's
SHORT = 0.05          # seconds of simulated time per example


def _short(data: dict) -> dict:
    sim = data.setdefault("simulation", {})
    out_dt = sim.get("output_dt", 0.01)
    sim["t_final"] = max(out_dt, round(SHORT / out_dt) * out_dt)
    data.pop("events", None)          # events past the new horizon would be refused, not mutated
    expect = data.get("expect")
    if isinstance(expect, dict):
        expect.pop("horizon", None)
    return data


BASES = [_short(yaml.safe_load(p.read_text())) for p in SCENARIOS]


def _deep(depth: int):
    out = 1.0
    for _ in range(depth):
        out = [out]
    return out


REPLACEMENTS = st.one_of(
    st.sampled_from([None, "", "100", "[/bold]", "[s]eaten", True, False, 0, -1, 1e308, -1e308, 1e-300,
                     math.inf, -math.inf, math.nan, [], {}, [1.0, 2.0, 3.0], [[1.0]], {"x": 1}, "zeros",
                     "pd", "rr_arm", "../escape", "\x00", "é" * 50, 10**30]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**6, max_value=10**6),
    st.text(max_size=30),
    st.integers(min_value=21, max_value=200).map(_deep),
)


@st.composite
def mutated_scenarios(draw):
    index = draw(st.integers(0, len(BASES) - 1))
    data = yaml.safe_load(yaml.safe_dump(BASES[index]))            # a deep copy
    paths = list(paths_of(data))
    path = draw(st.sampled_from(paths))
    kind = draw(st.sampled_from(KINDS))
    new = draw(REPLACEMENTS)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    if kind == "duplicate_text":
        # A key given twice: append the first top-level line again.
        return text + text.splitlines()[0] + "\n"
    data = mutate(data, path, kind, new)
    try:
        return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    except (yaml.YAMLError, ValueError):
        return text + "\n: [unbalanced\n"                    # unrepresentable: a YAML syntax error


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_scenarios())
def test_mutated_scenarios_exit_cleanly(monkeypatch_session, text):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scenario = tmp / "scenario.yaml"
        scenario.write_text(text, encoding="utf-8", errors="surrogateescape")
        out = tmp / "runs" / "out"
        err, stdout = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(stdout):
            code = main([str(scenario), "--out", str(out), "--no-figures", "--no-progress"])
        stderr = err.getvalue()
        hypothesis.event(f"exit {code}")
        assert code in (0, 2, 3), (code, stderr)
        assert "Traceback" not in stderr, stderr
        if code == 2:
            errors = [line for line in stderr.splitlines() if line.startswith("error:")]
            assert len(errors) == 1, stderr
        if code in (2, 3):
            assert not out.exists(), f"exit {code} left {out}: {stderr}"
            leftovers = list(out.parent.iterdir()) if out.parent.exists() else []
            assert not leftovers, f"exit {code} left {leftovers}: {stderr}"
        else:
            assert (out / "metrics.json").is_file()


@pytest.fixture(scope="module")
def monkeypatch_session():
    """No C compiler for the closed loops of this module: every example runs uncompiled."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CC", "/nonexistent/cc")
        yield mp
