"""derive/lemmas.py decides the identities each robot's manifest records (regressor identity with
and without friction, skew-symmetry of Hdot - 2C, symmetry of H) -- and refuses broken variants."""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from derive.lemmas import robot_lemmas

GENERATED = Path(__file__).resolve().parents[2] / "generated"


def test_the_paper_arm_satisfies_every_lemma(rr):
    assert robot_lemmas(rr) == {"regressor_identity": True, "regressor_identity_friction": True,
                                "skew_symmetry": True, "inertia_symmetric": True}


def test_a_wrong_theta_breaks_the_regressor_identity(rr):
    """Broken variant: theta with two entries swapped (m2 L1^2 <-> m2 lc2^2)."""
    theta = list(rr.regressor.theta_expr)
    theta[1], theta[2] = theta[2], theta[1]
    broken = replace(rr, regressor=replace(rr.regressor, theta_expr=tuple(theta)))
    assert robot_lemmas(broken)["regressor_identity"] is False


def test_a_non_christoffel_C_breaks_skew_symmetry(rr):
    """Broken variant: C scaled by 2 still gives C qd's shape but Hdot - 2C is not skew."""
    dyn = replace(rr.dynamics, C=2 * rr.dynamics.C)
    assert robot_lemmas(replace(rr, dynamics=dyn))["skew_symmetry"] is False


def test_a_wrong_friction_column_breaks_the_friction_identity(rr):
    Y = rr.regressor_friction.Y.copy()
    Y[0, -2] = 2 * Y[0, -2]
    broken = replace(rr, regressor_friction=replace(rr.regressor_friction, Y=Y))
    assert robot_lemmas(broken)["regressor_identity_friction"] is False


@pytest.mark.parametrize("folder", sorted(p.parent for p in GENERATED.glob("*/manifest.json")), ids=lambda p: p.name)
def test_every_shipped_robot_records_its_lemmas(folder):
    lemmas = json.loads((folder / "manifest.json").read_text())["lemmas"]
    assert lemmas == {"regressor_identity": True, "regressor_identity_friction": True, "skew_symmetry": True,
                      "inertia_symmetric": True}, folder.name


def test_lemmas_hold_for_a_prismatic_chain():
    from derive.description import parse_description
    from derive.pipeline import derive_robot
    desc = parse_description({"name": "prp", "links": [
        {"joint": "prismatic", "length": 0.4, "mass": 3.0, "angle": 1.5707963267948966},
        {"joint": "revolute", "length": 0.6, "mass": 2.0},
        {"joint": "prismatic", "length": 0.3, "mass": 1.0}]})
    assert all(robot_lemmas(derive_robot(desc)).values())
