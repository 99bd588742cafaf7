"""Robot's generated functions are declared on the class (rrarm/model/robot_functions.py), so help()
and IDEs see them with their shapes, and each one evaluates the robot's function at its p -- checked
against CasADi's own evaluation of the serialized Function (not the compiled binding).  A function
that a robot lacks raises MissingFunctionError (an AttributeError) naming the robot and what it lacks."""
from __future__ import annotations

import inspect
import json
import pydoc
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.model.generated import load_function
from rrarm.model.robot import MissingFunctionError, Robot

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(p.parent.name for p in (ROOT / "generated").glob("*/manifest.json"))


def functions_of(robot: str) -> dict:
    """{short name: signature} of a robot's public generated functions (its committed manifest)."""
    data = json.loads((ROOT / "generated" / robot / "manifest.json").read_text())
    return {k.removeprefix(data["prefix"]): v for k, v in data["functions"].items() if not k.endswith("_sc")}


ALL = sorted({name for r in SHIPPED for name in functions_of(r)})


@pytest.mark.parametrize("name", ALL)
def test_every_generated_function_is_declared_with_a_docstring(name):
    """Declared on the class (not attached to instances at run time), single and batch, with the
    arguments of the generated function (p aside) and a docstring that states a shape."""
    sig = next(functions_of(r)[name] for r in SHIPPED if name in functions_of(r))
    args = [i["name"] for i in sig["inputs"] if i["name"] != "p"]
    for attr in (name, f"{name}_batch") if args else (name,):
        member = inspect.getattr_static(Robot, attr, None)
        assert member is not None, f"Robot.{attr} is not declared"
        doc = getattr(Robot, attr).__doc__ or (member.fget.__doc__ if isinstance(member, property) else "")
        assert doc and "(" in doc and ")" in doc, f"Robot.{attr} has no docstring with a shape"
        if not isinstance(member, property):
            assert list(inspect.signature(getattr(Robot, attr)).parameters)[1:] == args, attr


def test_help_shows_the_functions_only_some_robots_have():
    text = pydoc.render_doc(Robot, renderer=pydoc.plaintext)
    for name in ("pose(self, q)", "task_J(self, q)", "Mx(self, q)", "Yx(self, q, qd, xrd, xrdd)", "H_batch(self, q)"):
        assert name in text, name
    assert "homogeneous transform of the tip frame" in text


def _args(sig, rng, robot, batch: int | None):
    out = []
    for spec in sig["inputs"]:
        if spec["name"] == "p":
            continue
        size = spec["shape"][0] * spec["shape"][1]
        out.append(rng.uniform(-1.0, 1.0, (batch, size) if batch else size))
    return out


@pytest.mark.parametrize("robot", SHIPPED)
def test_each_function_equals_casadis_evaluation(robot):
    r = rrarm.Robot.load(robot)
    rng = np.random.default_rng(7)
    assert not {k for k in vars(r) if not k.startswith("_")} & set(ALL), "functions attached to the instance"
    for name, sig in functions_of(robot).items():
        f = load_function(name, robot)
        args = _args(sig, rng, r, None)
        got = getattr(r, name) if not args else getattr(r, name)(*args)
        expected = np.array(f(*args, r.p))
        rows, cols = sig["outputs"][0]["shape"]
        assert np.shape(got) == ((rows,) if cols == 1 else (rows, cols)), (robot, name, np.shape(got))
        assert np.allclose(got, expected.reshape(np.shape(got)), rtol=1e-12, atol=1e-12), (robot, name)
        if args:
            batch = _args(sig, rng, r, 3)
            stacked = getattr(r, f"{name}_batch")(*batch)
            single = [getattr(r, name)(*(a[k] for a in batch)) for k in range(3)]
            assert np.allclose(stacked, np.stack(single), rtol=1e-12, atol=1e-12), (robot, name)


@pytest.mark.parametrize("robot, name", [(r, n) for r in SHIPPED for n in ALL if n not in functions_of(r)])
def test_a_missing_function_names_the_robot_and_what_is_missing(robot, name):
    r = rrarm.Robot.load(robot)
    assert not hasattr(r, name) and not r.has(name)
    with pytest.raises(MissingFunctionError, match=rf"^robot {robot} has no generated function '{name}': "):
        getattr(r, name)
    with pytest.raises(AttributeError):
        getattr(r, f"{name}_batch")


def test_jdot_shape_is_two_rows_planar_and_six_spatial():
    doc = Robot.Jdot.__doc__
    assert "(2, n)" in doc and "(6, n)" in doc
    for robot, rows in (("planar3", 2), ("puma560", 6), ("elbow3", 6), ("rr", 2)):
        r = rrarm.Robot.load(robot)
        assert r.Jdot(np.zeros(r.n), np.ones(r.n)).shape == (rows, r.n) == r.J(np.zeros(r.n)).shape
