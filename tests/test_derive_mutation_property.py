"""Property: random mutations of robot descriptions (planar YAML, a DH table, a URDF) never make
rrarm-derive print a traceback, hang or leave output behind on failure.

Each example takes a small description, changes one thing in it (YAML: a value to an absurd one,
a string, a list, a deep nesting, a deleted or unknown key, a key given twice; URDF: an attribute
to an absurd value, an element deleted or given twice, a tag renamed), writes it and runs
``derive.cli.main`` in-process.  Whatever the mutation: the exit code is 0 or 2; an exception
escaping main() is a failure; on 2 there is exactly one 'error:' line and neither the output
folder nor anything beside it (a hidden stage, a lock) exists; on 0 the folder is a loadable robot
folder.  The examples are derandomized, so CI sees the same ones every run (~1 min: most valid
mutations derive a 2-link robot).
"""
from __future__ import annotations

import contextlib
import copy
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

from derive.cli import main  # noqa: E402
from tests.mutations import paths_of  # noqa: E402 -- every path to a value
from tests.test_derive_hostile import arm  # noqa: E402

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parent.parent
PLANAR = {"name": "pair", "links": [{"joint": "revolute", "length": 0.6, "mass": 3.0, "com": 0.3, "friction": 0.1},
                                    {"joint": "prismatic", "length": 0.4, "mass": 1.0, "angle": 0.5}]}
DH = {"name": "duo", "convention": "modified", "gravity": [0, 0, -9.81], "dh": [
    {"joint": "revolute", "a": 0.0, "alpha": "pi/2", "d": 0.2, "mass": 2.0, "com": [0, 0.1, 0],
     "inertia": [[0.02, 0, 0], [0, 0.01, 0], [0, 0, 0.02]], "friction": 0.1},
    {"joint": "revolute", "a": 0.3, "alpha": 0.0, "theta": "-pi/6", "mass": 1.0, "com": [0.15, 0, 0],
     "inertia": [[0.001, 0, 0], [0, 0.008, 0], [0, 0, 0.008]]}]}
URDF = arm(extra='<link name="finger"><inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" '
                 'iyz="0" izz="1e-4"/></inertial></link><joint name="slide" type="prismatic"><parent link="fore"/>'
                 '<child link="finger"/><axis xyz="1 0 0"/><limit lower="0" upper="0.05" effort="1" velocity="1"/>'
                 '</joint>')

VALUES = st.one_of(
    st.sampled_from([None, "", "100", True, False, 0, -1, 1e308, -1e308, 1e-300, 1e30, math.inf, -math.inf, math.nan,
                     [], {}, [1.0, 2.0, 3.0], [[1.0]], {"x": 1}, "pi/0", "1e999*pi", "../escape", "\x00", "é" * 40,
                     "revolute", "prismatic", "standard", 10**30, 12]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**6, max_value=10**6),
    st.text(max_size=20),
)
ATTRIBUTE_VALUES = st.one_of(
    st.sampled_from(["", "nan", "inf", "-inf", "1e308", "-1", "0", "0 0 0", "1 2", "a b c", "1e-320 0 0",
                     "nan nan nan", "floating", "planar", "fixed", "continuous", "upper", "base", "nope", "&amp;",
                     "1 0 0 0", "x" * 200]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(alphabet="0123456789.-e ", max_size=12),
)


@st.composite
def yaml_mutation(draw, base):
    data = copy.deepcopy(base)
    path = draw(st.sampled_from(list(paths_of(data))))
    kind = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown_key", "duplicate"]))
    new = draw(VALUES)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    if kind == "duplicate":
        return text + text.splitlines()[0] + "\n"
    if not path:
        data = new if kind == "replace" else data
    else:
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        if kind == "replace":
            parent[path[-1]] = new
        elif kind == "delete":
            del parent[path[-1]]
        elif isinstance(parent[path[-1]], dict):
            parent[path[-1]]["no_such_field"] = new
    try:
        return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    except (yaml.YAMLError, ValueError):
        return text + "\n: [unbalanced\n"


@st.composite
def urdf_mutation(draw):
    text = URDF
    kind = draw(st.sampled_from(["attribute", "attribute", "attribute", "delete", "duplicate", "rename", "cut"]))
    if kind == "attribute":
        spans = [m.span(1) for m in re.finditer(r'="([^"]*)"', text)]
        a, b = draw(st.sampled_from(spans))
        value = draw(ATTRIBUTE_VALUES).replace('"', "").replace("<", "").replace("&", "&amp;")
        return text[:a] + value + text[b:]
    elements = list(re.finditer(r"<(link|joint|inertial|origin|axis|mass|inertia|dynamics)\b[^>]*?(/>|>.*?</\1>)",
                                text, flags=re.S))
    element = draw(st.sampled_from(elements))
    a, b = element.span()
    if kind == "delete":
        return text[:a] + text[b:]
    if kind == "duplicate":
        return text[:b] + text[a:b] + text[b:]
    if kind == "rename":                  # the opening tag only: unbalanced, or another element
        new = draw(st.sampled_from(["sensor", "transmission", "gazebo", "joint", "link"]))
        return text[:a + 1] + new + text[a + 1 + len(element.group(1)):]
    return text[:draw(st.integers(min_value=1, max_value=len(text) - 1))]


@st.composite
def mutated_descriptions(draw):
    kind = draw(st.sampled_from(["planar", "dh", "urdf"]))
    if kind == "urdf":
        return "robot.urdf", draw(urdf_mutation()), ["--tip", draw(st.sampled_from(["fore", "fore", "upper", "finger"]))]
    return "robot.yaml", draw(yaml_mutation(PLANAR if kind == "planar" else DH)), []


@settings(max_examples=90, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_descriptions())
def test_mutated_descriptions_exit_cleanly(example):
    name, text, extra = example
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / name
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        out = tmp / "robots" / "out"
        err, stdout = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(stdout):
            code = main([str(path), *extra, "--out", str(out)])
        stderr = err.getvalue()
        hypothesis.event(f"{name} exit {code}")
        assert code in (0, 2), (code, stderr)
        assert "Traceback" not in stderr, stderr
        if code == 2:
            errors = [line for line in stderr.splitlines() if line.startswith("error:")]
            assert len(errors) == 1 and stderr.strip().splitlines()[-1] == errors[0], stderr
            leftovers = list(out.parent.iterdir()) if out.parent.exists() else []
            assert not leftovers, f"exit 2 left {leftovers}: {stderr}"
        else:
            manifest = json.loads((out / "manifest.json").read_text())
            assert manifest["n"] >= 1 and sorted(p.name for p in out.parent.iterdir()) == ["out"]
