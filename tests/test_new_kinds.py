"""A new kind is one module: the worked example of docs/design.md §5 ("Every kind is declared in one
place") -- a plant, two references, a controller and its certificate, one entry each, no other file
touched -- imported from the document as it is written and run end to end: a scenario file names
them, rrarm.simulate and rrarm-sim run it, rrarm-verify certifies it.

    plant       point_masses:  m qdd_i + c qd_i = tau_i per joint, inputs q0, qd0 (z0) and m, c (p)
    reference   cosine:        q_d = A (1 - cos w t), bounded by (2 |A|, |A| w, |A| w^2)
                chirp:         q_d = A sin(w0 t + k t^2 / 2): qd_d grows with t, declares no bound
    controller  pd_feedforward: tau = m qdd_d + c qd_d - K_P e - K_D edot (the belief m, c)
    certificate pd_feedforward_exact: with the belief exact, m edd + (K_D + c) edot + K_P e = 0, so
                V = 1/2 (m edot^T edot + e^T K_P e), Vdot = -edot^T (K_D + c) edot: K_P > 0, K_D > 0,
                the belief equal to the plant, the trajectory bounded; no lemma of a robot

The run is checked against the closed form of that error equation (not against rrarm's numbers),
its numbers share one loop, and verify refuses the chirp, a wrong belief and a negative gain.
"""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.control.registry import unregister_controller
from rrarm.sim import loop_cache
from rrarm.sim.registry import PLANTS, REFERENCES
from rrarm.stability.certificate_registry import unregister_certificate

DESIGN = Path(__file__).resolve().parent.parent / "docs" / "design.md"


def worked_example() -> tuple[str, str]:
    """(the Python module, the scenario file) of the worked example, as docs/design.md writes them."""
    text = DESIGN.read_text().split("<!-- worked example -->", 1)[1]
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    scenario = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    return code, scenario


SCENARIO = worked_example()[1]


@pytest.fixture
def new_kinds(tmp_path):
    """The example imported as a module of its own (a file, so its code is part of the loops' keys)."""
    path = tmp_path / "new_kinds_example.py"
    path.write_text(worked_example()[0])
    spec = importlib.util.spec_from_file_location("new_kinds_example", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)            # registers the five entries
        yield module
    finally:
        sys.modules.pop(spec.name, None)
        unregister_controller("pd_feedforward")
        unregister_certificate("pd_feedforward_exact")
        PLANTS.unregister("point_masses")
        REFERENCES.unregister("cosine")
        REFERENCES.unregister("chirp")


def closed_form(t, e0, ed0, m, K_D, K_P):
    """e(t) of m e'' + K_D e' + K_P e = 0 (underdamped), e(0) = e0, e'(0) = ed0."""
    a, w = K_D / (2 * m), np.sqrt(K_P / m - (K_D / (2 * m)) ** 2)
    return np.exp(-a * t)[:, None] * (e0 * np.cos(w * t)[:, None] + (ed0 + a * e0) / w * np.sin(w * t)[:, None])


def test_new_kinds_run_end_to_end(new_kinds, tmp_path, capsys):
    from rrarm.cli.sim import main as sim_main
    from rrarm.cli.verify import main as verify_main
    from rrarm.stability.verify import verify_scenario
    path = tmp_path / "new_kinds.yaml"
    path.write_text(SCENARIO)
    s = rrarm.load_scenario(path)
    result = rrarm.simulate(s)
    # m e'' + (K_D + c) e' + K_P e = 0 with e(0) = q0 - q_d(0) = q0, e'(0) = qd0 - qd_d(0) = qd0
    expected = closed_form(result.t, np.array([0.2, -0.1]), np.array([0.0, 0.3]), 2.0, 9.0 + 0.5, 40.0)
    np.testing.assert_allclose(result.e, expected, atol=1e-9)
    assert np.abs(result.e[0]).max() > 0.09                # a transient, not a run that sits still
    (check,) = verify_scenario(s)
    assert check.ok and check.certificate == "pd_feedforward_exact", check.failures
    bounded = next(c for c in check.conditions if c.requirement == "bounded")
    assert bounded.value == "cosine: |q_d| <= (0.6, 0.4), |qd_d| <= (0.6, 0.6), |qdd_d| <= (1.2, 1.8)"
    assert verify_main([str(path)]) == 0
    out = tmp_path / "run"
    assert sim_main([str(path), "--out", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "new_kinds" and (out / "timeseries.csv").is_file()
    capsys.readouterr()


def test_new_kinds_share_one_loop_per_structure(new_kinds, tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text(SCENARIO)
    first = rrarm.simulate(rrarm.load_scenario(path))
    loops = loop_cache.build_count()
    path.write_text(SCENARIO.replace("K_P: 40.0", "K_P: 60.0").replace("m: 2.0, c: 0.5, q0", "m: 2.5, c: 0.7, q0")
                    .replace("omega: [2.0, 3.0]", "omega: [1.0, 1.5]"))
    second = rrarm.simulate(rrarm.load_scenario(path))
    assert loop_cache.build_count() == loops and not np.allclose(first.q, second.q)


@pytest.mark.parametrize("edit, failure", [
    (lambda s: s.replace("type: cosine", "type: chirp"),
     "q_d, qd_d, qdd_d bounded: not met (the chirp reference declares no bound on its signals: not certified)"),
    (lambda s: s.replace("K_D: 9.0, m: 2.0", "K_D: 9.0, m: 2.2"), "m, c equal: not met (differ: m 2.2 vs plant 2)"),
    (lambda s: s.replace("K_D: 9.0", "K_D: -9.0"), "K_D positive definite: not met (min eig -9)"),
], ids=["chirp", "belief", "negative-K_D"])
def test_verify_refuses_what_the_entries_do_not_support(new_kinds, tmp_path, edit, failure):
    from rrarm.stability.verify import verify_scenario
    path = tmp_path / "bad.yaml"
    path.write_text(edit(SCENARIO))
    (check,) = verify_scenario(rrarm.load_scenario(path))
    assert failure in check.failures, check.failures


def test_the_new_kinds_are_gone_when_unregistered():
    from rrarm.scenario.schema import ScenarioError, parse_scenario
    import yaml
    with pytest.raises(ScenarioError, match="plant: Input tag 'point_masses' found using 'type' does not match"):
        parse_scenario(yaml.safe_load(SCENARIO))


def test_the_new_kinds_specs_check_their_fields(new_kinds):
    """Bad input in the new kinds' fields is one line naming the field, like the shipped kinds'."""
    import yaml
    from rrarm.scenario.schema import ScenarioError, parse_scenario
    data = yaml.safe_load(SCENARIO)
    data["reference"]["amplitude"] = [0.3, 0.2, 0.1]
    with pytest.raises(ScenarioError, match=r"^<scenario>: reference\.amplitude: must have 2 entries \(one per joint"):
        parse_scenario(data)
    data = yaml.safe_load(SCENARIO)
    data["plant"]["m"] = -1.0
    with pytest.raises(ScenarioError, match=r"^<scenario>: plant\.m: "):
        parse_scenario(data)
    data = yaml.safe_load(SCENARIO)
    data["plant"] = {"type": "arm"}
    parse_scenario(data)                      # it needs no robot plant, and runs on the arm too
    data["plant"] = {"type": "linear"}
    data["reference"] = {"type": "circle", "center": [0.8, 0.2], "radius": 0.2, "period": 4.0}
    with pytest.raises(ScenarioError, match="controller: type pd_feedforward tracks joint-space references; a circle "
                                            "reference needs controller type opspace"):
        parse_scenario(data)
