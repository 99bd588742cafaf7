"""Bad input to rrarm-sim (docs/design.md §4): exit code 2, exactly one line on stderr that names the
file and the field, no traceback, nothing written (neither the --out folder nor a temporary
folder beside it, nor a default runs/ folder in the working directory).  A diverging run exits 3,
names the time, and writes nothing either."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rrarm.cli.sim
import yaml

from rrarm.cli.sim import main

BASE = {
    "name": "bad",
    "plant": {"type": "rr_arm"},
    "reference": {"type": "sinusoid"},
    "controller": {"type": "computed_torque", "K_P": 2000.0, "K_D": 1000.0},
    "simulation": {"t_final": 0.5, "dt": 0.001, "output_dt": 0.01},
}
PULSES = {"type": "pulses", "r1": {"high": 12.5, "period": 10.0, "width": 5.0},
          "r2": {"high": -12.5, "period": 10.0, "width": 5.0, "delay": 2.0}}
NAN, INF = float("nan"), float("inf")


def edit(**changes) -> dict:
    """BASE with top-level entries replaced (None removes one); nested dicts are merged one level."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for key, value in changes.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict) and not value.pop("_replace", False):
            out[key].update(value)
        else:
            out[key] = value
    return out


SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def shipped(name: str, **changes) -> dict:
    """scenarios/<name>.yaml as data, with dotted keys replaced ('reference.segments.3.period')."""
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    for dotted, value in changes.items():
        *head, last = dotted.split(".")
        node = data
        for key in head:
            node = node[int(key)] if isinstance(node, list) else node[key]
        node[int(last) if isinstance(node, list) else last] = value
    return data


def text_with(controller_lines: str) -> str:
    """A valid scenario file as text whose controller mapping ends with the given YAML lines."""
    return ("name: bad\nreference: {type: sinusoid}\ncontroller:\n  type: computed_torque\n"
            f"{controller_lines}\nsimulation: {{t_final: 0.5}}\n")


BOMB = "".join(f"x{k}: &a{k} [{', '.join([f'*a{k - 1}' if k else '1'] * 10)}]\n" for k in range(7))
DEEP = "[" * 5000 + "]" * 5000

# id -> (file content: a dict dumped as YAML or raw text/bytes, substrings the stderr line must hold)
CASES = {
    "unknown_top_level_key": (edit(colour="red"), ["colour"]),
    "unknown_nested_key": (edit(controller={"K_PP": 3.0}), ["controller.K_PP"]),
    "unknown_key_in_simulation": (edit(simulation={"dtt": 0.1}), ["simulation.dtt"]),
    "unknown_plant_parameter": (edit(plant={"params": {"mass1": 3.0}}), ["plant.params", "mass1"]),
    "wrong_type": (edit(simulation={"dt": "fast"}), ["simulation.dt"]),
    "wrong_type_gain": (edit(controller={"K_P": "big"}), ["controller.K_P"]),
    "negative_mass": (edit(plant={"params": {"m1": -1}}), ["plant.params", "m1"]),
    "zero_length": (edit(plant={"params": {"L2": 0.0}}), ["plant.params", "L2"]),
    "dt_zero": (edit(simulation={"dt": 0.0}), ["simulation.dt"]),
    "dt_negative": (edit(simulation={"dt": -0.001}), ["simulation.dt"]),
    "t_final_shorter_than_output_dt": (edit(simulation={"t_final": 0.005}), ["simulation", "t_final"]),
    "t_final_shorter_than_dt": (edit(simulation={"t_final": 0.0005}), ["simulation", "t_final"]),
    "t_final_zero": (edit(simulation={"t_final": 0.0}), ["simulation.t_final"]),
    "t_final_infinite": (edit(simulation={"t_final": INF}), ["simulation.t_final"]),
    "output_dt_not_a_multiple_of_dt": (edit(simulation={"dt": 0.003}), ["simulation", "output_dt"]),
    "gain_3x3": (edit(controller={"_replace": True, "type": "adaptive", "K_D": np.eye(3).tolist()}), ["controller.K_D"]),
    "Gamma_2x2": (edit(controller={"_replace": True, "type": "adaptive", "Gamma": np.eye(2).tolist()}),
                  ["controller.Gamma"]),
    "theta_hat0_wrong_length": (edit(controller={"_replace": True, "type": "adaptive", "theta_hat0": [1.0, 2.0]}),
                                ["controller.theta_hat0"]),
    "unknown_controller_type": (edit(controller={"_replace": True, "type": "lqr"}), ["controller", "lqr"]),
    "missing_reference": (edit(reference=None), ["reference"]),
    "missing_t_final": (edit(simulation={"_replace": True, "dt": 0.001}), ["simulation.t_final"]),
    "missing_controller": (edit(controller=None), ["controller"]),
    "pulses_reference_with_computed_torque": (edit(reference=PULSES), ["controller", "pulses"]),
    "sinusoid_reference_with_mrac": (edit(controller={"_replace": True, "type": "mrac"}), ["controller", "mrac"]),
    "event_after_t_final": (edit(events=[{"type": "payload", "time": 5.0, "mass": 2.0}]), ["events"]),
    "event_at_t_final": (edit(events=[{"type": "payload", "time": 0.5, "mass": 2.0}]), ["events"]),
    "name_dot": (edit(name="."), ["name"]),
    "name_dotdot": (edit(name=".."), ["name"]),
    "name_with_slash": (edit(name="a/b"), ["name"]),
    "t_final_not_a_multiple_of_output_dt": (edit(simulation={"t_final": 0.015}), ["simulation", "t_final"]),
    "event_infinite_mass": (edit(events=[{"type": "payload", "time": 0.2, "mass": INF}]), ["events", "mass"]),
    "nan_gain": (edit(controller={"K_D": NAN}), ["controller.K_D"]),
    "nan_in_gain_list": (edit(controller={"K_P": [2000.0, NAN]}), ["controller.K_P"]),
    "nan_mass": (edit(plant={"params": {"m2": NAN}}), ["plant.params", "m2"]),
    "nan_pid_gain": (edit(reference=PULSES, controller={"_replace": True, "type": "pid",
                                                         "gains": {"q1": {"Kp": NAN, "Ki": -78.0, "Kd": -4.5, "N": 974.0}}}),
                     ["controller.gains.q1.Kp"]),
    "zero_pid_filter": (edit(reference=PULSES, compare={"p": {"type": "pid", "gains": {"q1": {"Kp": 1, "Ki": 1, "Kd": 1, "N": 0}}}},
                             controller=None), ["compare.p.gains.q1.N"]),
    "nan_initial_state": (edit(plant={"q0": [NAN, 0.0]}), ["plant.q0"]),
    "nan_amplitude": (edit(reference={"amplitude": [NAN, 0.1]}), ["reference.amplitude"]),
    "nan_linear_plant_coefficient": (edit(plant={"_replace": True, "type": "linear", "a1": NAN}, reference=PULSES,
                                          controller={"_replace": True, "type": "pid"}), ["plant.a1"]),
    "negative_tau_max": (edit(simulation={"tau_max": -1.0}), ["simulation.tau_max"]),
    "nan_tau_max": (edit(simulation={"tau_max": NAN}), ["simulation.tau_max"]),
    "expect_horizon_after_t_final": (edit(expect={"horizon": 5.0}), ["expect.horizon"]),
    "both_controller_and_compare": (edit(compare={"a": {"type": "computed_torque"}}), ["controller", "compare"]),
    "bad_name": (edit(name="../escape"), ["name"]),
    "invalid_yaml_syntax": ("name: bad\nreference: {type: sinusoid\ncontroller: [\n", ["YAML", "line"]),
    "yaml_is_a_list": ("- name: bad\n- reference: {type: sinusoid}\n", ["mapping"]),
    "yaml_is_a_scalar": ("just a string\n", ["mapping"]),
    "empty_file": ("", []),
    "not_utf8": (b"\xff\xfe\x00name: bad\n", []),
    # YAML that safe_load would accept silently or choke on (rrfiles.yaml12)
    "duplicate_key": (text_with("  K_D: 100\n  K_D: -5"), ["controller.K_D", "duplicate key 'K_D'", "line 5", "line 6"]),
    "duplicate_top_level_key": ("name: bad\nname: other\n", ["name", "duplicate key 'name'", "line 1", "line 2"]),
    "duplicate_key_in_flow_mapping": (text_with("  K_P: 1\n  model: {m1: 3, m1: 4}"), ["controller.model.m1", "twice on line 6"]),
    "deeply_nested_list": (text_with(f"  K_P: {DEEP}"), ["controller.K_P", "nested deeper than 20"]),
    "deeply_nested_mapping": (text_with("  model: " + "{a: " * 40 + "1" + "}" * 40), ["controller.model.a", "deeper than 20"]),
    "list_of_20000_entries": (text_with(f"  K_P: [{', '.join(['1'] * 20000)}]"), ["controller.K_P", "more than 10000 entries"]),
    "list_of_1e7_entries": (lambda: text_with("  K_P: [" + "0," * 10**7 + "0]"), ["larger than 1048576 bytes"]),
    "alias_bomb": (text_with("  K_P: 1") + BOMB, ["more than 100000 values", "aliases expanded"]),
    "recursive_alias": (text_with("  K_P: &k [1, *k]"), ["controller.K_P", "alias *k is used inside the value it names"]),
    "python_tag": (text_with("  K_P: !!python/object/apply:os.system [echo hi]"), ["not valid YAML", "python/object"]),
    "unknown_tag": (text_with("  K_P: !big 3"), ["not valid YAML", "!big"]),
    # strings and booleans are not numbers (nor numbers flags)
    "string_gain": (edit(controller={"K_D": "100"}), ["controller.K_D", "must be a number, got the string '100'"]),
    "string_in_gain_list": (edit(controller={"K_P": [2000.0, "1000"]}), ["controller.K_P", "got the string '1000'"]),
    "string_in_gain_matrix": (edit(controller={"K_P": [[2000.0, 0], ["0", 2000.0]]}), ["controller.K_P", "got the string '0'"]),
    "boolean_t_final": (edit(simulation={"t_final": True}), ["simulation.t_final", "must be a number, got the boolean true"]),
    "boolean_dt": (edit(simulation={"dt": False}), ["simulation.dt", "got the boolean false"]),
    "string_in_pair": (edit(plant={"q0": ["0.1", 0.0]}), ["plant.q0", "got the string '0.1'"]),
    "string_parameter": (edit(plant={"params": {"m1": "3"}}), ["plant.params.m1", "got the string '3'"]),
    "string_tau_max": (edit(simulation={"tau_max": "50"}), ["simulation.tau_max", "got the string '50'"]),
    "string_pid_gain": (edit(reference=PULSES, controller={"_replace": True, "type": "pid",
                                                            "gains": {"q1": {"Kp": "1", "Ki": 1, "Kd": 1, "N": 9}}}),
                        ["controller.gains.q1.Kp", "got the string '1'"]),
    "string_pulse_level": (edit(reference={**PULSES, "r1": {**PULSES["r1"], "high": "12.5"}},
                                controller={"_replace": True, "type": "pid"}), ["reference.r1.high", "string '12.5'"]),
    "null_gain": (edit(controller={"K_P": None}), ["controller.K_P", "must be a number, got null"]),
    "integer_flag": (edit(reference={"_replace": True, "type": "setpoint", "q_d": [0.1, 0.2]},
                          controller={"_replace": True, "type": "pd", "K_P": 100, "K_D": 20, "gravity_compensation": 1}),
                     ["controller.gravity_compensation", "must be true or false"]),
    "boolean_elbow": (shipped("opspace", **{"controller.elbow": True}), ["controller.elbow", "must be 1 or -1"]),
    "nan_theta_hat0": (edit(controller={"_replace": True, "type": "adaptive", "theta_hat0": [0.0] * 8 + [NAN]}),
                       ["controller.theta_hat0", "must be a finite number, got nan"]),
    "string_theta_hat0_entry": (edit(controller={"_replace": True, "type": "adaptive", "theta_hat0": [0.0] * 8 + ["1"]}),
                                ["controller.theta_hat0", "got the string '1'"]),
    # compare
    "compare_empty": (edit(controller=None, compare={}), ["compare", "must name at least one controller"]),
    "compare_label_with_slash": (edit(controller=None, compare={"../x": {"type": "computed_torque"}}),
                                 ["compare", "'../x'"]),
    # runs that would exhaust memory or time (rrarm.sim.limits)
    "t_final_1e9": (edit(simulation={"t_final": 1.0e9}), ["simulation.t_final", "RK4 steps", "MAX_RK4_STEPS"]),
    "t_final_1e5": (edit(simulation={"t_final": 1.0e5}), ["simulation.t_final", "MB", "--max-memory MB"]),
    "t_final_1e6": (edit(simulation={"t_final": 1.0e6}), ["simulation.t_final", "RK4 steps", "MAX_RK4_STEPS"]),
    "dt_1e-12": (edit(simulation={"dt": 1.0e-12}), ["simulation.dt", "RK4 steps"]),
    "t_final_1e308": (edit(simulation={"t_final": 1.0e308}), ["simulation", "not a finite number of RK4 steps"]),
    "dt_subnormal": (edit(simulation={"dt": 1.0e-320, "output_dt": 1.0e-320}), ["simulation", "not a finite number"]),
    "t_final_integer_of_400_digits": (edit(simulation={"t_final": 10**400}), ["simulation.t_final", "401 digits"]),
    "output_dt_1e-8": (edit(simulation={"dt": 1.0e-8, "output_dt": 1.0e-8}), ["simulation.t_final", "5e+07 samples", "output_dt"]),
    "dt_1e-9": (edit(simulation={"dt": 1.0e-9, "output_dt": 1.0e-9}), ["simulation.dt", "RK4 steps", "MAX_RK4_STEPS"]),
    "pulse_period_1e-8": (edit(reference={**PULSES, "r1": {"high": 1.0, "period": 1.0e-8, "width": 0.5e-8}},
                               controller={"_replace": True, "type": "pid"}), ["reference.r1.period", "RK4 steps"]),
    "pulse_width_below_20_steps": (edit(reference={**PULSES, "r2": {"high": 1.0, "period": 10.0, "width": 0.01}},
                                        controller={"_replace": True, "type": "pid"}), ["reference.r2.width", "fewer than 20"]),
    "pulse_low_time_below_20_steps": (edit(reference={**PULSES, "r2": {"high": 1.0, "period": 10.0, "width": 9.999}},
                                           controller={"_replace": True, "type": "pid"}), ["reference.r2.width", "low time"]),
    "pulse_switches_too_often": (edit(reference={**PULSES, "r1": {"high": 1.0, "period": 0.05, "width": 0.025}},
                                      controller={"_replace": True, "type": "pid"}, simulation={"t_final": 400.0}),
                                 ["reference.r1.period", "switches", "MAX_PULSE_SWITCHES"]),
    "sinusoid_omega_too_fast": (edit(reference={"omega": [1.0e5, 1.0]}), ["reference.omega", "2 pi / omega"]),
    "circle_period_below_dt": (shipped("opspace", **{"reference.period": 1.0e-4}), ["reference.period", "RK4 steps"]),
    "force_sine_period_below_20_steps": (shipped("force", **{"reference.segments.3.period": 0.01}),
                                         ["reference.segments.3.period", "fewer than 20"]),
}


def run_cli(tmp_path, monkeypatch, capsys, scenario_arg, *extra):
    """main() from an empty working directory, --out in a folder of its own."""
    work = tmp_path / "work"
    work.mkdir(exist_ok=True)
    monkeypatch.chdir(work)
    out = tmp_path / "results" / "x"
    code = main([str(scenario_arg), "--out", str(out), "--no-progress", *extra])
    captured = capsys.readouterr()
    return code, captured, out, work


def assert_bad_input(code, captured, out, work, must_name, expect_code=2):
    err = captured.err
    assert code == expect_code, f"exit {code} (want {expect_code}); stderr: {err[-600:]}"
    assert "Traceback" not in err
    lines = err.splitlines()
    if expect_code == 3:
        # A diverging run may first have been warned about by the stability check
        # (rrarm.stability.verify); the error itself is still one line, the last.
        warnings = [ln for ln in lines[:-1] if ln.startswith("warning: ")]
        assert len(warnings) == len(lines) - 1, f"only warnings may precede the error, got {lines}"
        lines = lines[-1:]
    assert len(lines) == 1 and err.endswith("\n"), f"want exactly one line on stderr, got {lines}"
    for piece in must_name:
        assert piece in lines[0], f"{piece!r} not named in: {lines[0]}"
    assert not out.exists(), "output folder written"
    assert not out.parent.exists() or not any(out.parent.iterdir()), \
        f"left behind: {list(out.parent.iterdir())}"
    assert not any(work.iterdir()), f"wrote into the working directory: {list(work.iterdir())}"


def write_case(tmp_path, name, content) -> Path:
    folder = tmp_path / "in"
    folder.mkdir(exist_ok=True)
    path = folder / f"{name}.yaml"
    if callable(content):         # large contents are made when needed
        content = content()
    if isinstance(content, dict):
        path.write_text(yaml.safe_dump(content, sort_keys=False))
    elif isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


def test_the_base_scenario_is_valid(tmp_path, monkeypatch, capsys):
    """So that each case below fails because of its one change."""
    path = write_case(tmp_path, "base", BASE)
    code, captured, out, _ = run_cli(tmp_path, monkeypatch, capsys, path, "--no-figures")
    assert code == 0, captured.err
    assert (out / "timeseries.csv").is_file()


@pytest.mark.parametrize("name", list(CASES))
def test_bad_scenario_file(name, tmp_path, monkeypatch, capsys):
    content, must_name = CASES[name]
    path = write_case(tmp_path, name, content)
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    assert_bad_input(code, captured, out, work, [str(path), *must_name])


def test_a_sweep_file_is_named_as_one(tmp_path, monkeypatch, capsys):
    path = write_case(tmp_path, "sweep", "name: s\nbase: mrac.yaml\ngrid: {controller.K_D: [1.0, 2.0]}\n")
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    assert_bad_input(code, captured, out, work, [str(path), "base: this is a sweep file", "rrarm-sweep"])


def test_missing_file(tmp_path, monkeypatch, capsys):
    path = tmp_path / "in" / "nowhere.yaml"
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    assert_bad_input(code, captured, out, work, [str(path)])


def test_a_folder_instead_of_a_file(tmp_path, monkeypatch, capsys):
    path = tmp_path / "in" / "folder.yaml"
    path.mkdir(parents=True)
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    assert_bad_input(code, captured, out, work, [str(path)])


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "0.005", "0.015"])
def test_bad_t_final_option(value, tmp_path, monkeypatch, capsys):
    path = write_case(tmp_path, "base", BASE)
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path, "--t-final", value)
    assert_bad_input(code, captured, out, work, [str(path), "--t-final"])


def test_unwritable_out_folder_exits_2_before_running(tmp_path, monkeypatch, capsys):
    path = write_case(tmp_path, "base", BASE)
    blocker = tmp_path / "file"
    blocker.write_text("not a folder\n")
    code = rrarm.cli.sim.main([str(path), "--out", str(blocker / "x"), "--no-progress"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and "--out" in err[-1] and str(path) in err[-1] and "Traceback" not in "\n".join(err)


def test_bad_input_leaves_an_earlier_run_untouched(tmp_path, monkeypatch, capsys):
    out = tmp_path / "results" / "x"
    out.mkdir(parents=True)
    (out / "metrics.json").write_text("{}\n")
    path = write_case(tmp_path, "m1", CASES["negative_mass"][0])
    code, captured, _, _ = run_cli(tmp_path, monkeypatch, capsys, path)
    assert code == 2
    assert sorted(p.name for p in out.parent.iterdir()) == ["x"]
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json"] and (out / "metrics.json").read_text() == "{}\n"


# -- diverging runs: exit 3 ----------------------------------------------------------------------------
DIVERGING = {
    "pd_huge_negative_damping": edit(reference={"_replace": True, "type": "setpoint", "q_d": [0.5, -0.3]},
                                     controller={"_replace": True, "type": "pd", "K_P": 100.0, "K_D": -1.0e4}),
    "compare_with_one_diverging": edit(reference={"_replace": True, "type": "setpoint", "q_d": [0.5, -0.3]}, controller=None,
                                       compare={"steady": {"type": "computed_torque"},
                                                "wild": {"type": "pd", "K_P": 100.0, "K_D": -1.0e4}}),
    "adaptive_wrong_sign_low_bound": edit(controller={"_replace": True, "type": "adaptive", "Gamma": -1.0e3},
                                          simulation={"state_bound": 10.0}),
}


@pytest.mark.parametrize("name", list(DIVERGING))
def test_diverging_run_exits_3_and_names_the_time(name, tmp_path, monkeypatch, capsys):
    path = write_case(tmp_path, name, DIVERGING[name])
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    which = ["compare.wild: simulation diverged"] if "compare" in DIVERGING[name] else []
    assert_bad_input(code, captured, out, work, [str(path), "diverged", "t = ", *which], expect_code=3)


def test_divergence_time_is_the_first_sample_outside_the_bound(tmp_path, monkeypatch, capsys):
    """PD with slightly negative damping from a small offset: |state| grows past 5 at 5.62 s, in
    the second compiled chunk (a chunk is 500 samples = 5 s).  The CLI names that time; the run to
    the sample before stays inside the bound and the next sample leaves it."""
    import rrarm
    from rrarm.control import PD
    from rrarm.sim.plants import ArmPlant
    from rrarm.sim.references import Setpoint
    from rrarm.sim.simulate import SimulationDiverged, simulate

    scenario = edit(plant={"q0": [0.01, 0.0]},
                    reference={"_replace": True, "type": "setpoint", "q_d": [0.0, 0.0]},
                    controller={"_replace": True, "type": "pd", "K_P": 100.0, "K_D": -0.2, "gravity_compensation": True},
                    simulation={"t_final": 20.0, "state_bound": 5.0})
    path = write_case(tmp_path, "slow_divergence", scenario)
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    assert_bad_input(code, captured, out, work, [str(path), "t = "], expect_code=3)

    plant, controller = ArmPlant(q0=(0.01, 0.0)), PD(100 * np.eye(2), -0.2 * np.eye(2), True)
    with pytest.raises(SimulationDiverged) as info:
        simulate(plant, controller, Setpoint((0.0, 0.0)), t_final=20.0, state_bound=5.0)
    t_div = info.value.time
    assert t_div > 5.0
    assert f"t = {t_div:.4g}" in captured.err
    free = simulate(plant, controller, Setpoint((0.0, 0.0)), t_final=round(t_div, 2), state_bound=1e6)
    size = np.abs(np.column_stack([free.q, free.qd])).max(axis=1)
    assert np.all(size[:-1] <= 5.0) and size[-1] > 5.0
    assert isinstance(info.value, rrarm.SimulationDiverged)


# -- the real console script ---------------------------------------------------------------------------
def test_console_script_bad_input(tmp_path):
    exe = Path(sys.executable).with_name("rrarm-sim")
    assert exe.exists(), f"{exe} is not installed"
    path = write_case(tmp_path, "m1", CASES["negative_mass"][0])
    out = tmp_path / "results" / "x"
    proc = subprocess.run([str(exe), str(path), "--out", str(out)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "plant.params" in lines[0] and "m1" in lines[0], lines
    assert "Traceback" not in proc.stderr
    assert not out.exists() and not (tmp_path / "results").exists() and not (tmp_path / "runs").exists()
