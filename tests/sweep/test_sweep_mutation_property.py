"""Property: random mutations of the shipped sweep files give exit 0 or 2 with one 'error:' line,
never a traceback, and never partial output (the pattern of tests/scenarios/test_mutation_property.py).

Each example takes sweep_payload.yaml or sweep_gains.yaml cut to a few short runs (2 draws or 2
values per axis, 0.3 s), changes one value somewhere in it (a number to an absurd one, a string,
a list, a 10^12 count, a deleted or unknown key, a key given twice, ...) and runs rrarm-sweep
in-process: --dry-run first (exit 0 or 2; nothing written either way), then the real command
into a fresh --out on the test cluster when the plan is small (at most 8 runs of at most 1 s) or
was refused (the refusal must then leave no folder).  A real run that succeeds leaves the table
and a marker that lists every file of the folder.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import re
import tempfile
from pathlib import Path

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from tests.mutations import KINDS, mutate, paths_of  # noqa: E402

from rrarm.cli.sweep import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _short(name: str) -> dict:
    data = yaml.safe_load((ROOT / "scenarios" / name).read_text())
    data["base"] = str(ROOT / "scenarios" / data["base"])
    data["overrides"]["simulation.t_final"] = 0.3
    if "events" in data["overrides"]:
        data["overrides"]["events"] = [{"type": "payload", "time": 0.1, "mass": 1.0}]
        data["metrics"] = ["segments[1].max_abs_e_settled", "joints[0].iae"]
    if "monte_carlo" in data:
        data["monte_carlo"]["draws"] = 2
        data["controllers"] = data["controllers"][:2]
    else:
        data["grid"] = {"controller.K_D": [20.0, 50.0], "controller.lam": {"linspace": [4.0, 7.0, 2]}}
    return data


BASES = [_short("sweep_payload.yaml"), _short("sweep_gains.yaml")]


REPLACEMENTS = st.one_of(
    st.sampled_from([None, "", "100", "[/bold]", True, False, 0, -1, 1, 2, 10**12, 1e308, -1e308, 1e-300,
                     math.inf, math.nan, [], {}, [1.0, 2.0], [[1.0]], {"x": 1}, {"linspace": [1.0, 2.0, 10**12]},
                     {"uniform": [5.0, 1.0]}, {"normal": [0.0, 1.0], "size": 10**9}, "joints[7].iae",
                     "theta.error_norm", "controller.nope", "events[3].mass", "tcp://127.0.0.1:1", "../escape",
                     "\x00", "é" * 40]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**6, max_value=10**6),
    st.text(max_size=20),
)


@st.composite
def mutated_sweeps(draw):
    data = yaml.safe_load(yaml.safe_dump(BASES[draw(st.integers(0, len(BASES) - 1))]))
    path = draw(st.sampled_from(list(paths_of(data))))
    kind = draw(st.sampled_from(KINDS))
    new = draw(REPLACEMENTS)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    if kind == "duplicate_text":
        return text + text.splitlines()[0] + "\n"
    try:
        return yaml.safe_dump(mutate(data, path, kind, new), sort_keys=False, allow_unicode=True)
    except (yaml.YAMLError, ValueError):
        return text + "\n: [unbalanced\n"


def _cli(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def _clean_refusal(code, stderr):
    assert code in (0, 2), (code, stderr)
    assert "Traceback" not in stderr, stderr
    if code == 2:
        assert len([ln for ln in stderr.splitlines() if ln.startswith("error:")]) == 1, stderr
        assert not [ln for ln in stderr.splitlines() if not ln.startswith(("error:", "warning:"))], stderr


def _small(text: str, stdout: str) -> bool:
    runs = re.search(r": (\d+) runs \(", stdout)
    try:
        t_final = yaml.safe_load(text)["overrides"]["simulation.t_final"]
    except Exception:                                  # noqa: BLE001 -- not the shape we cut: not small
        return False
    return runs is not None and int(runs.group(1)) <= 8 and isinstance(t_final, (int, float)) and 0 < t_final <= 1


@pytest.fixture(scope="module")
def address(cluster):
    return cluster


@settings(max_examples=30, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture])
@given(text=mutated_sweeps())
def test_mutated_sweep_files_exit_cleanly(address, text):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sweep = tmp / "sweep.yaml"
        sweep.write_text(text, encoding="utf-8", errors="surrogateescape")
        code, stdout, stderr = _cli(sweep, "--dry-run")
        hypothesis.event(f"dry-run exit {code}")
        _clean_refusal(code, stderr)
        assert sorted(p.name for p in tmp.iterdir()) == ["sweep.yaml"]
        if code == 0 and not _small(text, stdout):
            return
        out = tmp / "runs" / "out"
        code, stdout, stderr = _cli(sweep, "--out", out, "--scheduler", address, "--no-progress", "--no-figures")
        hypothesis.event(f"run exit {code}")
        _clean_refusal(code, stderr)
        if code == 2:
            assert not (tmp / "runs").exists(), f"exit 2 left {list((tmp / 'runs').rglob('*'))}: {stderr}"
        else:
            assert (out / "table.parquet").is_file()
            listed = set(json.loads((out / ".rrarm-run").read_text())["files"])
            on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {".rrarm-run"}
            assert on_disk <= listed
