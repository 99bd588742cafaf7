"""rrarm-verify on a scenario's extreme numbers (a gain of 1e308): no LinAlgError traceback.  A
finite matrix is checked on M / max|M| (Gamma = 1e308 I is positive definite); numbers that
overflow (K_D + D = inf, non-finite eigenvalues) are one row "not checkable", not met."""
from __future__ import annotations

import numpy as np
import pytest

from rrarm.scenario.schema import parse_scenario
from rrarm.stability.certificates import requirement_met
from rrarm.stability.verify import verify_scenario

BASE = {"name": "x", "plant": {"type": "rr_arm"}, "reference": {"type": "sinusoid"}, "simulation": {"t_final": 1.0}}


def _rows(checks):
    return [c for ch in checks for c in ch.conditions]


@pytest.mark.parametrize("field", ["Gamma", "K_D", "lam"])
def test_huge_finite_gains_are_checked(field):
    s = parse_scenario({**BASE, "controller": {"type": "adaptive", field: 1.0e308}})
    checks = verify_scenario(s)
    assert checks and all("not checkable" not in c.value for c in _rows(checks))
    assert all(c.met is not False for c in _rows(checks)), [c.value for c in _rows(checks)]   # 1e308 I > 0


def test_overflowing_condition_is_one_row_not_met():
    s = parse_scenario({**BASE, "plant": {"type": "rr_arm", "params": {"d1": 1.7e308}},
                        "controller": {"type": "pd", "K_P": 100.0, "K_D": 1.7e308}})
    (check,) = verify_scenario(s)
    bad = [c for c in check.conditions if c.subject == "K_D + D"]
    assert len(bad) == 1 and bad[0].met is False and bad[0].value.startswith("not checkable:")
    assert not check.ok and any("K_D + D positive definite: not met (not checkable" in f for f in check.failures)


@pytest.mark.parametrize("requirement", ["positive definite", "symmetric positive definite", "Hurwitz", "> 0"])
def test_requirement_met_never_raises(requirement):
    for M in (np.full((2, 2), np.inf), np.array([[1e308, 1e308], [-1e308, 1e308]]), np.diag([1e308, -1e308])):
        met, value = requirement_met(requirement, M)
        assert isinstance(met, bool) and isinstance(value, str)
    met, value = requirement_met(requirement, np.full((2, 2), np.inf))
    assert met is False and value.startswith("not checkable"), (met, value)
    assert requirement_met(requirement, np.diag([1e308, -1e308]))[0] is False


@pytest.mark.parametrize("controller", [
    {"type": "adaptive", "Gamma": 1.0e308}, {"type": "pd", "K_P": 1.0e308, "K_D": 1.0e308},
    {"type": "hybrid", "linear": {"Q": 1.0e308}}, {"type": "mrac", "linear": {"gamma": 1.0e308}}])
def test_cli_one_table_no_traceback(controller, tmp_path, capsys):
    import yaml

    from rrarm.cli.verify import main
    linear = "linear" in controller
    data = {**BASE, "controller": controller}
    if linear or controller["type"] in ("hybrid", "mrac"):
        data["reference"] = {"type": "pulses", "r1": {"high": 1.0, "period": 10.0, "width": 5.0},
                             "r2": {"high": 1.0, "period": 10.0, "width": 5.0}}
        data["plant"] = {"type": "linear"}
    path = tmp_path / "x.yaml"
    path.write_text(yaml.safe_dump(data))
    code = main([str(path)])
    out, err = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in out + err and "LinAlgError" not in out + err
