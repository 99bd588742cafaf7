"""rrarm-tune end to end (docs/tuning.md): the table, --json, --write (a scenario copy that loads and
simulates with the new gains), and every refusal: one line on stderr naming the option, exit 2,
nothing written."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import rrarm
from rrarm.cli.tune import main

PAPER_Q1 = {"Kp": -37.81, "Ki": -78.28, "Kd": -4.541, "N": 974.0}      # Table II, q1 - q_d1


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    return code, capsys.readouterr()


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_the_linear_plant_by_default_prints_the_table(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")                              # one table row per line
    code, out = run(capsys, "--bandwidth", "8", "--phase-margin", "50")
    assert code == 0, out.err
    assert "rrarm-tune: w_c = 8 rad/s, PM = 50 deg" in out.out
    assert "Table II q1 (q - q_d)" in out.out and "-37.81" in out.out
    assert out.err == ""


def test_json_holds_the_numbers(tmp_path, capsys):
    path = tmp_path / "tuned.json"
    code, out = run(capsys, "--bandwidth", "12", "--phase-margin", "55", "--N", "300", "--json", path)
    assert code == 0, out.err
    doc = json.loads(path.read_text())
    assert doc["target"] == {"bandwidth": 12.0, "phase_margin": 55.0, "N": 300.0, "ti_td": 4.0}
    assert [j["joint"] for j in doc["joints"]] == [1, 2]
    for j in doc["joints"]:
        pid = j["pid"]
        # the reported loop is what eq. 27 with these gains does on 1/(s^2 + 3 s + 25), at w_c
        s = 12j
        L = (pid["Kp"] + pid["Ki"] / s + pid["Kd"] * pid["N"] * s / (s + pid["N"])) / (s**2 + 3 * s + 25)
        assert abs(L) == pytest.approx(1.0, rel=1e-9)
        assert 180 + math.degrees(np.angle(L)) == pytest.approx(55.0, abs=1e-7)
        assert j["loop"]["crossover_rad_s"] == pytest.approx([12.0]) and j["loop"]["stable"] is True
        assert j["loop"]["phase_margin_deg"] == pytest.approx([55.0])
        assert doc["scenario_gains"][f"q{j['joint']}"] == {k: -pid[k] if k != "N" else pid[k] for k in pid}
    assert doc["joints"][0]["table_ii"]["blocks"]["q"] == PAPER_Q1
    assert doc["coupled"] is None


def test_write_copies_the_scenario_with_the_gains_and_it_simulates(tmp_path, capsys, paths):
    source = paths.scenarios / "pid.yaml"
    out_file = tmp_path / "pid_tuned.yaml"
    code, out = run(capsys, "--robot", "rr", "--q0", "0,0", "--bandwidth", "10", "--scenario", source,
                    "--write", out_file, "--json", tmp_path / "n.json")
    assert code == 0, out.err
    assert listing(tmp_path) == ["n.json", "pid_tuned.yaml"]          # no temporary file left
    doc = json.loads((tmp_path / "n.json").read_text())
    scenario = rrarm.load_scenario(out_file)
    assert scenario.name == "pid_tuned_wc10_pm60"                   # named for the gains it holds
    assert "Table II" not in scenario.description and "crossover 10 rad/s, phase margin 60 deg" in scenario.description
    assert out.err.startswith(f"checked: {out_file} simulated over its 400 s without diverging")
    gains = {b: spec.model_dump() for b, spec in scenario.controller.gains.items()}
    assert gains == doc["scenario_gains"]
    assert gains["q1"]["Kp"] < 0 and gains["qd2"] == {"Kp": 0.0, "Ki": 0.0, "Kd": 0.0, "N": 100.0}
    raw = yaml.safe_load(out_file.read_text())
    assert "expect" not in raw and raw["reference"] == yaml.safe_load(source.read_text())["reference"]

    tuned = rrarm.simulate(scenario.with_horizon(0.5))
    original = rrarm.simulate(rrarm.load_scenario(source).with_horizon(0.5))
    assert np.all(np.isfinite(tuned.q)) and np.all(np.isfinite(tuned.tau))
    assert not np.allclose(tuned.tau, original.tau)                   # the new gains are the ones used
    # The torque is eq. 27 with the written gains on e = q - q_d, from the run's own PID states
    # (integrator z, derivative filter z_f): tau_i = Kp e_i + Ki z + Kd N (e_i - z_f), the qd blocks off.
    col = {name: k for k, name in enumerate(tuned.xc_names)}
    for i in (1, 2):
        g = gains[f"q{i}"]
        z, z_f = tuned.xc[:, col[f"pid_q{i}_int"]], tuned.xc[:, col[f"pid_q{i}_filt"]]
        e = tuned.e[:, i - 1]
        expect = g["Kp"] * e + g["Ki"] * z + g["Kd"] * g["N"] * (e - z_f)
        np.testing.assert_allclose(tuned.tau[:, i - 1], expect, rtol=1e-9, atol=1e-9)


def test_an_existing_file_is_refused_then_replaced_with_force(tmp_path, capsys, paths):
    target = tmp_path / "out.yaml"
    target.write_text("mine\n")
    code, out = run(capsys, "--scenario", paths.scenarios / "pid.yaml", "--write", target)
    assert code == 2 and "--write" in out.err and "exists" in out.err
    assert target.read_text() == "mine\n" and listing(tmp_path) == ["out.yaml"]
    code, out = run(capsys, "--scenario", paths.scenarios / "pid.yaml", "--write", target, "--force")
    assert code == 0, out.err
    assert rrarm.load_scenario(target).controller.type == "pid" and listing(tmp_path) == ["out.yaml"]


def test_every_pid_controller_of_a_compare_scenario_gets_the_gains(tmp_path, capsys, paths):
    target = tmp_path / "cl.yaml"
    code, out = run(capsys, "--bandwidth", "15", "--scenario", paths.scenarios / "compare_linear.yaml",
                    "--write", target)
    assert code == 0, out.err
    scenario = rrarm.load_scenario(target)
    kp = {label: c.gains["q1"].Kp if hasattr(c, "gains") else None for label, c in scenario.compare.items()}
    assert kp["pid"] == kp["hybrid"] < 0 and kp["mrac"] is None


def test_a_relative_robot_folder_is_rewritten_for_the_new_place(tmp_path, capsys, paths, monkeypatch):
    src_dir, out_dir = tmp_path / "src", tmp_path / "elsewhere" / "deeper"
    src_dir.mkdir()
    out_dir.mkdir(parents=True)
    # Run from a folder deeper than OUT's: the copy is checked against OUT's folder, not the current
    # one (the check once took the current folder, which held only where '..' clamps at the root).
    work = tmp_path / "a" / "b" / "c" / "d" / "e" / "f"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    robot = os.path.relpath(paths.root / "generated" / "planar3", src_dir)
    pulses = {f"r{i}": {"low": 0.0, "high": 1.0, "period": 10.0, "width": 5.0, "delay": 0.0} for i in (1, 2, 3)}
    block = {"Kp": -1.0, "Ki": 0.0, "Kd": 0.0, "N": 100.0}
    gains = {f"{b}{i}": block for b in ("q", "qd") for i in (1, 2, 3)}
    source = src_dir / "p3.yaml"
    source.write_text(yaml.safe_dump({"name": "p3", "robot": robot, "plant": {"type": "arm"},
                                      "reference": {"type": "pulses", **pulses},
                                      "controller": {"type": "pid", "gains": gains},
                                      "simulation": {"t_final": 1.0, "dt": 0.001}}))
    rrarm.load_scenario(source)
    code, out = run(capsys, "--robot", "planar3", "--bandwidth", "10", "--scenario", source,
                    "--write", out_dir / "p3.yaml")
    assert code == 0, out.err
    written = rrarm.load_scenario(out_dir / "p3.yaml")
    assert written.robot_model.name == "planar3" and written.controller.gains["q3"].Kp < 0
    assert (out_dir / yaml.safe_load((out_dir / "p3.yaml").read_text())["robot"]).resolve() == \
        (paths.root / "generated" / "planar3").resolve()


# -- refusals: one line naming the option, exit 2, nothing written --------------------------------
BAD = [
    (["--bandwidth", "0"], "--bandwidth"),
    (["--bandwidth", "-3"], "--bandwidth"),
    (["--bandwidth", "nan"], "--bandwidth"),
    (["--bandwidth", "abc"], "--bandwidth"),
    (["--phase-margin", "0"], "--phase-margin"),
    (["--phase-margin", "90"], "--phase-margin"),
    (["--phase-margin", "120"], "--phase-margin"),
    (["--phase-margin", "nan"], "--phase-margin"),
    (["--N", "0"], "--N"),
    (["--N", "-100"], "--N"),
    (["--robot", "no_such_robot"], "--robot"),
    (["--robot", "rr", "--q0", "0.1,0.2,0.3"], "--q0"),
    (["--robot", "rr", "--q0", "0.1,nan"], "--q0"),
    (["--robot", "rr", "--q0", "0.1,x"], "--q0"),
    (["--q0", "0,0"], "--q0"),                                         # the linear plant has no q0
    (["--plant", "linear", "--robot", "rr"], "--robot"),
    (["--bandwidth", "1"], "--phase-margin"),                          # unreachable: see test_tuning
    (["--robot", "rr", "--q0", "0.3,0.5", "--bandwidth", "5"], "--phase-margin"),   # a second crossover
    (["--scenario", "{scenarios}/pid.yaml", "--write", "{tmp}/missing/out.yaml"], "--write"),
    (["--scenario", "{scenarios}/pid.yaml", "--write", "{tmp}/a_file/out.yaml"], "--write"),
    (["--scenario", "{scenarios}/pid.yaml", "--write", "{tmp}/ok.yaml", "--json", "{tmp}/missing/x.json"], "--json"),
    (["--json", "{tmp}"], "--json"),                                   # a folder
    (["--write", "{tmp}/ok.yaml"], "--write"),                         # without --scenario
    (["--scenario", "{scenarios}/pd.yaml", "--write", "{tmp}/ok.yaml"], "--scenario"),   # no PID in it
    (["--scenario", "{tmp}/none.yaml", "--write", "{tmp}/ok.yaml"], "--scenario"),
    (["--robot", "planar3", "--scenario", "{scenarios}/pid.yaml", "--write", "{tmp}/ok.yaml"], "--scenario"),
]


@pytest.mark.parametrize("argv, option", BAD, ids=[" ".join(a).replace("{", "").replace("}", "") for a, _ in BAD])
def test_bad_input_is_one_line_naming_the_option(tmp_path, capsys, paths, argv, option):
    (tmp_path / "a_file").write_text("")
    before = listing(tmp_path)
    argv = [a.format(tmp=tmp_path, scenarios=paths.scenarios) for a in argv]
    code, out = run(capsys, *argv)
    assert code == 2
    lines = out.err.strip().splitlines()
    assert len([ln for ln in lines if not ln.startswith("warning: ")]) == 1, out.err
    assert option in lines[-1] and "Traceback" not in out.err
    assert out.out == ""
    assert listing(tmp_path) == before                                 # nothing written, no temporary file


def test_the_entry_point_refuses_in_one_line(paths):
    """`rrarm-tune` is declared in pyproject.toml; python -m runs the same main()."""
    assert 'rrarm-tune = "rrarm.cli.tune:main"' in (paths.root / "pyproject.toml").read_text()
    proc = subprocess.run([sys.executable, "-m", "rrarm.cli.tune", "--phase-margin", "95"],
                          capture_output=True, text=True, timeout=600, cwd=paths.root)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["error: --phase-margin: must be between 0 and 90 degrees "
                                                "(exclusive), got 95"]


def test_a_closed_stdout_is_not_an_error(tmp_path, paths):
    """`rrarm-tune ... >&-`: no table to show, the --json file is written, exit 0."""
    path = tmp_path / "n.json"
    proc = subprocess.run(["bash", "-c", f'"{sys.executable}" -m rrarm.cli.tune --json "{path}" >&-'],
                          capture_output=True, text=True, timeout=600, cwd=paths.root)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and json.loads(path.read_text())["joints"][0]["loop"]["stable"] is True
