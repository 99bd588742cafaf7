"""rrarm-verify and rrarm.stability.verify: the certificates of generated/rr/certificates.json checked against
each scenario's numbers, the hyperstability conditions of the hybrid loop, the exit codes, and a
numeric check that the controllers rrarm runs are the laws that were certified.

Exit codes (rrarm/cli/verify.py): 0 certified, 1 not certified, 2 bad input.  The hybrid scenarios
exit 1: the hybrid error model of joint 2 (Table II, Q = I) is not positive real, so the paper's
hyperstability condition (eq. 26) fails -- a failure, not a warning.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

import rrarm
import rrarm.cli.verify as verify_cli
import rrarm.stability.certificates as certs
import rrarm.stability.verify as verify
from rrarm.cli.verify import EXIT_BAD_INPUT, EXIT_NOT_CERTIFIED, EXIT_OK
from rrarm.stability.verify import verify_scenario, verify_warning

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.yaml") if not p.name.startswith("sweep_"))

# What each scenario of scenarios/ must give: (exit code, a failure every run must report).
# A sampled-data loop and a MuJoCo plant are outside the continuous-time proofs about the model.
SAMPLED = "the loop continuous in time, exact measurements: not met"
OTHER_PLANT = "the plant the robot's model (H, C, G, D of its generated folder): not met"
EXPECTED = {
    "sampled_adaptive": (EXIT_NOT_CERTIFIED, SAMPLED),
    **{f"mujoco_{k}": (EXIT_NOT_CERTIFIED, OTHER_PLANT)
       for k in ("rr", "armature", "friction", "limits", "payload", "puma560")},
    "adaptive": (EXIT_OK, None),
    "computed_torque": (EXIT_OK, None),
    "mrac": (EXIT_OK, None),
    "pd": (EXIT_OK, None),
    "opspace": (EXIT_OK, None),
    "force": (EXIT_OK, None),
    "force_wall": (EXIT_OK, None),
    "force_unknown_stiffness": (EXIT_OK, None),
    "pid": (EXIT_NOT_CERTIFIED, "no certificate for controller type 'pid'"),
    "hybrid": (EXIT_NOT_CERTIFIED, "joint 2 (Table II, Q = I) positive real: not met"),
    "compare": (EXIT_NOT_CERTIFIED, "joint 2 (Table II, Q = I) positive real: not met"),
    "compare_linear": (EXIT_NOT_CERTIFIED, "joint 2 (Table II, Q = I) positive real: not met"),
    "payload": (EXIT_NOT_CERTIFIED, "after 200 s (2 kg payload): differ in"),
    # other robots: the joint-space certificates of rr, through the lemmas of their manifests
    "planar3_adaptive": (EXIT_OK, None),
    "planar3_geared_adaptive": (EXIT_OK, None),
    "planar3_mrac": (EXIT_OK, None),
    "rp_computed_torque": (EXIT_OK, None),
    "rr_standard_adaptive": (EXIT_OK, None),
    "puma560_adaptive": (EXIT_NOT_CERTIFIED, "after 20 s (2 kg payload): differ in"),
    "puma560_mrac": (EXIT_OK, None),
    # operational space on planar3 (x, y, phi): the same lemmas (rrarm.stability.certificate_registry: each entry's lemmas)
    "opspace_planar3": (EXIT_OK, None),
    "force_wall_planar3": (EXIT_OK, None),
    # operational space on the spatial elbow arm (x, y, z): the lemmas of its manifest, friction set to 0
    "opspace_elbow3": (EXIT_OK, None),
    "opspace_puma560": (EXIT_OK, None),
}


def run_main(capsys, *argv):
    code = verify_cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(autouse=True)
def fresh_cache():
    certs.load_certificates.cache_clear()
    yield
    certs.load_certificates.cache_clear()


# -- every scenario file ----------------------------------------------------------------------------
@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_scenario(path, capsys, monkeypatch):
    # A wide console: the table wraps at the terminal's width (80 columns when there is none, as under
    # a parallel test worker), and the failure's text is looked for in one line of it.
    monkeypatch.setenv("COLUMNS", "400")
    code, out, err = run_main(capsys, path)
    checks = verify_scenario(rrarm.load_scenario(path))
    assert code == (EXIT_OK if all(c.ok for c in checks) else EXIT_NOT_CERTIFIED), out + err
    assert ("NOT certified" in out) == (code == EXIT_NOT_CERTIFIED)
    if path.stem in EXPECTED:
        want, failure = EXPECTED[path.stem]
        assert code == want, out
        if failure is not None:
            assert any(failure in f for c in checks for f in c.failures), [c.failures for c in checks]
            assert failure in out.replace("\n", " ") or failure.split(":")[0] in out
    else:
        pytest.skip(f"{path.name}: no expectation recorded here yet (exit {code}, consistent with the checks)")


def test_scenarios_have_expectations():
    """A new scenario file should get its row in EXPECTED (this test names the missing ones)."""
    missing = sorted(p.stem for p in SCENARIOS if p.stem not in EXPECTED)
    if missing:
        pytest.skip(f"no expected verdict yet for {missing}")


def test_hybrid_reports_each_hyperstability_condition():
    """Joint 1: PR but not SPR; joint 2: not even PR; the MRAC error block alone: SPR."""
    (check,) = verify_scenario(rrarm.load_scenario(ROOT / "scenarios" / "hybrid.yaml"))
    hyper = {(c.subject.split(" (")[0], c.requirement): c.met for c in check.conditions if c.source == "hyperstability"}
    assert hyper == {
        ("MRAC error block b^T P", "strictly positive real"): True,
        ("hybrid error model, joint 1", "positive real"): True,
        ("hybrid error model, joint 1", "strictly positive real"): False,
        ("hybrid error model, joint 2", "positive real"): False,
        ("hybrid error model, joint 2", "strictly positive real"): False,
    }
    assert check.certificate == "hybrid_adaptive_pid" and check.holds is False   # s^T u_pid
    assert any("u_pid zero is not met" in f for f in check.failures)


def test_linear_mrac_error_block_is_spr():
    checks = verify_scenario(rrarm.load_scenario(ROOT / "scenarios" / "compare_linear.yaml"))
    mrac = next(c for c in checks if c.label == "mrac")
    assert mrac.ok and mrac.certificate == "linear_mrac"
    assert any(c.requirement == "strictly positive real" and c.met for c in mrac.conditions)


def test_cli_in_a_subprocess():
    """The console entry point's module, as rrarm-verify runs it."""
    proc = subprocess.run([sys.executable, "-m", "rrarm.cli.verify", str(ROOT / "scenarios" / "hybrid.yaml")],
                          capture_output=True, text=True, cwd=ROOT, timeout=600, env={"COLUMNS": "200",
                                                                                     **_env()})
    assert proc.returncode == EXIT_NOT_CERTIFIED, proc.stderr
    assert "positive real" in proc.stdout and "NOT certified" in proc.stdout


def _env():
    import os
    return {k: v for k, v in os.environ.items() if k != "COLUMNS"}


# -- without a file: every certificate ------------------------------------------------------------------
def test_all_certificates_listing(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "400")
    code, out, _ = run_main(capsys)
    assert code == EXIT_OK
    doc = certs.load_certificates()
    for name in doc["order"]:
        assert name[:20] in out
    assert "refused (as it must)" in out and "every broken variant is refused" in out


# -- bad input: exit 2, one line ------------------------------------------------------------------------
def test_bad_scenario_file(tmp_path, capsys):
    data = yaml.safe_load((ROOT / "scenarios" / "pd.yaml").read_text())
    data["controller"]["K_D"] = [1.0, 2.0, 3.0]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    code, out, err = run_main(capsys, path)
    assert code == EXIT_BAD_INPUT and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "K_D" in lines[0]
    code, _, err = run_main(capsys, tmp_path / "missing.yaml")
    assert code == EXIT_BAD_INPUT and "cannot read" in err and len(err.strip().splitlines()) == 1


def copy_checkout(tmp_path):
    shutil.copytree(ROOT / "generated", tmp_path / "generated", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "derive", tmp_path / "derive", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "generated" / "rr"          # the certificates belong to the robot 'rr'


def test_stale_or_missing_certificates_are_refused(tmp_path, monkeypatch, capsys):
    folder = copy_checkout(tmp_path)
    monkeypatch.setattr(certs, "certificates_path", lambda: folder / "certificates.json")
    assert certs.load_certificates()["format"] == 1          # the copy is fresh
    certs.load_certificates.cache_clear()
    core = tmp_path / "derive" / "certificates" / "core.py"
    core.write_text(core.read_text() + "\n# an edit\n")
    with pytest.raises(certs.CertificatesUnavailable, match="stale.*python -m derive.certificates"):
        certs.load_certificates()
    certs.load_certificates.cache_clear()
    code, _, err = run_main(capsys)
    assert code == EXIT_BAD_INPUT and "stale" in err
    certs.load_certificates.cache_clear()
    (folder / "certificates.json").unlink()
    code, _, err = run_main(capsys, ROOT / "scenarios" / "pd.yaml")
    assert code == EXIT_BAD_INPUT and "missing" in err


def test_an_empty_compare_is_bad_input(tmp_path, capsys):
    """compare: {} used to load (and be "certified": no controller, no failure)."""
    data = yaml.safe_load((ROOT / "scenarios" / "compare.yaml").read_text())
    data["compare"] = {}
    data.pop("expect", None)
    path = tmp_path / "empty.yaml"
    path.write_text(yaml.safe_dump(data))
    code, out, err = run_main(capsys, path)
    assert code == EXIT_BAD_INPUT and out == "" and "certified" not in err
    assert err.strip().splitlines() == [f"error: {path}: compare: must name at least one controller"]


@pytest.fixture
def generated_copy(tmp_path, monkeypatch):
    """rrarm.model.locate.generated_dir -> a copy of generated/ (without derive/ beside it, so
    only the file hashes of manifest.json are checked), caches cleared before and after."""
    import rrarm.model.generated as gf
    import rrarm.model.locate as locate
    folder = tmp_path / "generated"
    shutil.copytree(ROOT / "generated", folder, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(locate, "generated_dir", lambda: folder)
    gf.manifest.cache_clear()
    certs.load_certificates.cache_clear()
    yield folder
    monkeypatch.undo()
    gf.manifest.cache_clear()
    certs.load_certificates.cache_clear()


def test_hand_edited_certificates_are_refused(generated_copy, tmp_path, capsys):
    """Turning the condition "K_D + D" into "-K_D - D" in certificates.json would certify K_D =
    -100: manifest.json's sha256 of the file refuses it (exit 2, one line)."""
    data = yaml.safe_load((ROOT / "scenarios" / "adaptive.yaml").read_text())
    data["controller"]["K_D"] = -100.0
    path = tmp_path / "negative.yaml"
    path.write_text(yaml.safe_dump(data))
    code, out, _ = run_main(capsys, path)
    assert code == EXIT_NOT_CERTIFIED and "K_D + D" in out          # the copy itself is good

    cert = generated_copy / "rr" / "certificates.json"
    text = cert.read_text()
    assert '"K_D + D"' in text
    cert.write_text(text.replace('"K_D + D"', '"-K_D - D"'))
    certs.load_certificates.cache_clear()
    import rrarm.model.generated as gf
    gf.manifest.cache_clear()
    for argv in ((path,), ()):
        code, out, err = run_main(capsys, *argv)
        lines = err.strip().splitlines()
        assert code == EXIT_BAD_INPUT and "certified" not in out, out
        assert len(lines) == 1 and "certificates.json differs from its manifest entry" in lines[0], lines
    with pytest.raises(certs.CertificatesUnavailable, match="edited by hand"):
        certs.load_certificates()


# -- conditions with the scenario's numbers -------------------------------------------------------------
def scenario_with(name, tmp_path, **changes):
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    for dotted, value in changes.items():
        node = data
        *head, last = dotted.split(".")
        for key in head:
            node = node.setdefault(key, {})
        node[last] = value
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return rrarm.load_scenario(path)


def failures(scenario):
    return [f for c in verify_scenario(scenario) for f in c.failures]


def test_gains_that_break_a_condition(tmp_path):
    assert failures(scenario_with("adaptive", tmp_path)) == []
    bad = failures(scenario_with("adaptive", tmp_path, **{"controller.K_D": -1.0}))
    assert any("K_D + D positive definite: not met" in f for f in bad)
    bad = failures(scenario_with("adaptive", tmp_path, **{"controller.lam": [[1.0, 0.0], [0.0, -2.0]]}))
    assert any("-lam Hurwitz: not met" in f for f in bad)
    bad = failures(scenario_with("adaptive", tmp_path, **{"controller.Gamma": [10.0] * 8 + [-1.0]}))
    assert any("Gamma symmetric positive definite: not met" in f for f in bad)


def test_friction_decides_which_adaptive_certificate(tmp_path):
    """theta without d1, d2 on a plant with friction: the -s^T D qrd term stays; with them: fine."""
    bad = failures(scenario_with("adaptive", tmp_path, **{"plant.params": {"d1": 0.5, "d2": 0.2}}))
    assert any("-s^T D qrd" in f and "D zero is not met" in f for f in bad)
    good = scenario_with("adaptive", tmp_path, **{"plant.params": {"d1": 0.5, "d2": 0.2},
                                                  "controller.friction": True, "controller.Gamma": 10.0})
    (check,) = verify_scenario(good)
    assert check.ok and check.certificate == "adaptive_joint_space"


def test_pd_without_gravity_compensation(tmp_path):
    """The shifted equilibrium is unique when min eig K_P > k_g, k_g = g sqrt((m1 lc1 + m2 L1 +
    m2 lc2)^2 + 3 (m2 lc2)^2) = 80.4 for the paper's arm."""
    k_g = 9.81 * np.sqrt((10 * 0.5 + 2.5 * 1.0 + 2.5 * 0.25) ** 2 + 3 * (2.5 * 0.25) ** 2)
    (check,) = verify_scenario(scenario_with("pd", tmp_path, **{"controller.gravity_compensation": False,
                                                                "controller.K_P": 60.0}))
    assert check.certificate == "pd_uncompensated" and not check.ok
    bound = next(c for c in check.conditions if c.requirement == "min eigenvalue >")
    assert bound.met is False and f"bound {k_g:.4g}" in bound.value
    (check,) = verify_scenario(scenario_with("pd", tmp_path, **{"controller.gravity_compensation": False,
                                                                "controller.K_P": 100.0}))
    assert check.ok


def test_pd_gravity_model_must_be_the_plant(tmp_path):
    bad = failures(scenario_with("pd", tmp_path, **{"controller.model": {"m2": 3.0}}))
    assert any("G_hat equal: not met" in f for f in bad)


def test_computed_torque_numeric_lyapunov(tmp_path):
    (check,) = verify_scenario(rrarm.load_scenario(ROOT / "scenarios" / "computed_torque.yaml"))
    a_e = next(c for c in check.conditions if c.subject == "A_e")
    assert a_e.met and "A_e^T P + P A_e = -I" in a_e.value
    # The slow pole of s^2 + 1000 s + 2000: -2.004.
    assert "max Re eig -2.004" in a_e.value
    bad = failures(scenario_with("computed_torque", tmp_path, **{"controller.K_D": -10.0}))
    assert any("A_e Hurwitz: not met" in f for f in bad)


def test_force_knows_the_spring(tmp_path):
    bad = failures(scenario_with("force", tmp_path, **{"controller.k_e": 900.0}))
    assert any("k_e equal: not met" in f for f in bad)


# -- rrarm-sim's warning ---------------------------------------------------------------------------------
def test_verify_warning(monkeypatch):
    assert verify_warning(rrarm.load_scenario(ROOT / "scenarios" / "pd.yaml")) is None
    msg = verify_warning(rrarm.load_scenario(ROOT / "scenarios" / "hybrid.yaml"))
    assert msg.startswith("stability not certified:") and "\n" not in msg
    assert "joint 2" in msg and "positive real: not met" in msg

    def boom(scenario):
        raise RuntimeError("no certificates here")
    monkeypatch.setattr(verify, "verify_scenario", boom)
    assert verify_warning(None) == "stability certificates not checked: no certificates here"


def test_import_does_not_import_sympy(tmp_path):
    code = ("import sys, rrarm.stability.verify as v; v.load_certificates(); "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('sympy', 'derive')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr


# -- the controllers rrarm runs are the laws that were certified ---------------------------------------
def _num(x):
    return np.asarray(ca.DM(x)).ravel()


def _hdot(arm, q, qd, h=1e-6):
    return (arm.H(q + h * qd) - arm.H(q - h * qd)) / (2 * h)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_slotine_li_vdot_at_random_states(seed):
    """Vdot of V = 1/2 (s^T H s + theta_tilde^T Gamma^-1 theta_tilde) along rrarm's SlotineLi and
    the plant with friction (theta with d1, d2), computed numerically: -s^T (K_D + D) s."""
    from rrarm.control import SlotineLi
    rng = np.random.default_rng(seed)
    arm = rrarm.RRArm(d1=0.7, d2=0.3)
    A = rng.standard_normal((11, 11))
    Gamma = A @ A.T + 11 * np.eye(11)
    K_D = np.array([[50.0, 5.0], [-3.0, 40.0]])
    lam = np.array([[4.0, 1.0], [0.0, 6.0]])
    c = SlotineLi(K_D=K_D, lam=lam, Gamma=Gamma, theta_hat0=np.zeros(11), friction=True)
    q, qd, theta_hat = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 11)
    ref = {"q_d": ca.DM(rng.uniform(-1, 1, 2)), "qd_d": ca.DM(rng.uniform(-1, 1, 2)),
           "qdd_d": ca.DM(rng.uniform(-1, 1, 2))}
    tau, theta_hat_dot = c.law(0.0, ca.DM(q), ca.DM(qd), ca.DM(theta_hat), ref)
    tau, theta_hat_dot = _num(tau), _num(theta_hat_dot)
    qdd = arm.forward_dynamics(q, qd, tau)
    s, qrd, qrdd = (_num(x) for x in c.sliding(ca.DM(q), ca.DM(qd), ref))
    e_dot = qd - _num(ref["qd_d"])
    sdot = qdd - (_num(ref["qdd_d"]) - lam @ e_dot)
    theta_tilde = theta_hat - arm.theta_friction
    H = arm.H(q)
    Vdot = s @ H @ sdot + 0.5 * s @ _hdot(arm, q, qd) @ s + theta_tilde @ np.linalg.solve(Gamma, theta_hat_dot)
    expected = -s @ (K_D + arm.D) @ s
    assert Vdot == pytest.approx(expected, rel=1e-7, abs=1e-8)
    assert np.allclose(qrdd, _num(ref["qdd_d"]) - lam @ e_dot)


def test_pd_and_computed_torque_at_random_states():
    from rrarm.model.arm import ArmParameters
    from rrarm.control import PD, ComputedTorque
    rng = np.random.default_rng(5)
    params = ArmParameters(d1=0.4, d2=0.9)
    arm = rrarm.RRArm(params)
    K_P, K_D = np.array([[30.0, 4.0], [4.0, 20.0]]), np.array([[8.0, 1.0], [-1.0, 6.0]])
    q, qd = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
    q_d = rng.uniform(-1, 1, 2)
    # PD with gravity compensation, set-point: Vdot = -qd^T (K_D + D) qd.
    tau, _ = PD(K_P, K_D, True, params).law(0.0, ca.DM(q), ca.DM(qd), ca.DM.zeros(0, 1), {"q_d": ca.DM(q_d)})
    qdd = arm.forward_dynamics(q, qd, _num(tau))
    Vdot = qd @ arm.H(q) @ qdd + 0.5 * qd @ _hdot(arm, q, qd) @ qd + (q - q_d) @ K_P @ qd
    assert Vdot == pytest.approx(-qd @ (K_D + arm.D) @ qd, rel=1e-7)
    # Computed torque with the exact model: edd + K_D edot + K_P e = 0.
    ref = {"q_d": ca.DM(q_d), "qd_d": ca.DM(rng.uniform(-1, 1, 2)), "qdd_d": ca.DM(rng.uniform(-1, 1, 2))}
    tau, _ = ComputedTorque(K_P, K_D, params).law(0.0, ca.DM(q), ca.DM(qd), ca.DM.zeros(0, 1), ref)
    qdd = arm.forward_dynamics(q, qd, _num(tau))
    e, ed, edd = q - q_d, qd - _num(ref["qd_d"]), qdd - _num(ref["qdd_d"])
    assert np.allclose(edd + K_D @ ed + K_P @ e, 0, atol=1e-9)


def test_mass_dependent_bound_is_checked_after_a_payload_too():
    """PD without gravity compensation needs min eig K_P above a bound that grows with the masses
    (80.4 for the default arm): K_P = 90 holds before a 5 kg grasp and fails after it."""
    from rrarm.scenario.schema import parse_scenario
    from rrarm.stability.verify import verify_scenario

    def scenario(events):
        return parse_scenario({"name": "pd_payload", "reference": {"type": "setpoint", "q_d": [0.3, 0.2]},
                               "controller": {"type": "pd", "K_P": 90.0, "K_D": 20.0},
                               "simulation": {"t_final": 2.0}, "events": events})
    assert all(c.ok for c in verify_scenario(scenario([])))
    assert not all(c.ok for c in verify_scenario(scenario([{"type": "payload", "time": 1.0, "mass": 5.0}])))


# -- robots other than rr: a certificate applies when the lemmas it rests on hold -----------------------
def _lemma_checks(check):
    return {c.subject.split(":")[0]: (c.met, c.value) for c in check.conditions if c.subject.startswith("lemma ")}


def test_planar3_adaptive_rests_on_its_lemmas():
    scenario = rrarm.load_scenario(ROOT / "scenarios" / "planar3_adaptive.yaml")
    (check,) = verify_scenario(scenario)
    lemmas = _lemma_checks(check)
    assert set(lemmas) == {"lemma regressor_identity", "lemma skew_symmetry"}
    assert all(met for met, _ in lemmas.values()) and check.ok


def test_rr_needs_no_lemma():
    (check,) = verify_scenario(rrarm.load_scenario(ROOT / "scenarios" / "adaptive.yaml"))
    assert _lemma_checks(check) == {}


@pytest.mark.parametrize("lemmas, value", [(None, "not proved"), ({"regressor_identity": True}, "not proved"),
                                           ({"regressor_identity": True, "skew_symmetry": False}, "refuted")])
def test_a_missing_or_refuted_lemma_refuses_the_certificate(monkeypatch, lemmas, value):
    """Broken variants: the manifest records no lemmas (yet), or skew-symmetry refuted."""
    scenario = rrarm.load_scenario(ROOT / "scenarios" / "planar3_adaptive.yaml")
    robot = scenario.build_plant().robot
    if lemmas is None:
        monkeypatch.delitem(robot.manifest, "lemmas")
    else:
        monkeypatch.setitem(robot.manifest, "lemmas", lemmas)
    (check,) = verify_scenario(scenario)
    met, text = _lemma_checks(check)["lemma skew_symmetry"]
    assert met is False and value in text and not check.ok
    assert any("lemma skew_symmetry" in f for f in check.failures)
