"""Bad `simulation.control` in a scenario (rrarm-sim exit 2, one line naming the file and the field,
nothing written; the helpers of tests/scenarios/test_bad_scenarios.py), and bad Sampling arguments
to simulate() (a ValueError naming the argument, before any graph is built)."""
from __future__ import annotations

import pytest

from rrarm.sim.sampling import Sampling
from rrarm.sim.simulate import simulate
from tests.scenarios.test_bad_scenarios import BASE, assert_bad_input, edit, run_cli, write_case
from tests.scenarios.test_reference_stepper import cases

NAN = float("nan")


def control(**fields) -> dict:
    return edit(simulation={**BASE["simulation"], "control": {"rate": 500.0, **fields}})


CASES = {
    "rate_not_a_multiple_of_dt": (control(rate=300.0), ["simulation", "control.rate", "whole multiple of dt"]),
    "output_dt_not_a_multiple_of_the_period": (control(rate=40.0), ["simulation", "output_dt", "control period"]),
    "rate_zero": (control(rate=0.0), ["simulation.control.rate"]),
    "rate_negative": (control(rate=-100.0), ["simulation.control.rate"]),
    "rate_string": (control(rate="500"), ["simulation.control.rate", "the string '500'"]),
    "rate_nan": (control(rate=NAN), ["simulation.control.rate"]),
    "rate_missing": (edit(simulation={**BASE["simulation"], "control": {"delay_samples": 1}}),
                     ["simulation.control.rate"]),
    "delay_negative": (control(delay_samples=-1), ["simulation.control.delay_samples"]),
    "delay_fraction": (control(delay_samples=1.5), ["simulation.control.delay_samples", "must be an integer"]),
    "delay_boolean": (control(delay_samples=True), ["simulation.control.delay_samples", "the boolean true"]),
    "delay_too_long": (control(delay_samples=1001), ["simulation.control.delay_samples", "1000"]),
    "noise_negative": (control(noise={"q": -1e-3}), ["simulation.control.noise.q", ">= 0"]),
    "noise_wrong_length": (control(noise={"qd": [1e-3, 1e-3, 1e-3]}), ["simulation.control.noise.qd", "2 numbers"]),
    "noise_unknown_key": (control(noise={"q": 1e-3, "tau": 1.0}), ["simulation.control.noise.tau"]),
    "noise_nan": (control(noise={"q": NAN}), ["simulation.control.noise.q"]),
    "quantization_zero": (control(quantization=0.0), ["simulation.control.quantization", "positive"]),
    "quantization_wrong_length": (control(quantization=[4096, 4096, 4096]), ["simulation.control.quantization"]),
    "saturation_negative": (control(saturation=[50.0, -1.0]), ["simulation.control.saturation", "positive"]),
    "saturation_wrong_length": (control(saturation=[50.0, 20.0, 1.0]), ["simulation.control.saturation"]),
    "seed_negative": (control(seed=-1), ["simulation.control.seed"]),
    "seed_fraction": (control(seed=0.5), ["simulation.control.seed", "must be an integer"]),
    "unknown_key": (control(hold="first-order"), ["simulation.control.hold"]),
    "tau_max_and_control": (edit(simulation={**BASE["simulation"], "tau_max": 50.0, "control": {"rate": 500.0}}),
                            ["simulation", "tau_max", "control.saturation"]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_control(name, tmp_path, monkeypatch, capsys):
    content, must_name = CASES[name]
    path = write_case(tmp_path, name, content)
    code, captured, out, work = run_cli(tmp_path, monkeypatch, capsys, path)
    assert_bad_input(code, captured, out, work, [str(path), *must_name])


def test_the_base_with_control_is_valid(tmp_path, monkeypatch, capsys):
    path = write_case(tmp_path, "good", control(delay_samples=1, noise={"q": 1e-4, "qd": [1e-3, 2e-3]},
                                                quantization=4096, saturation=[400.0, 200.0], seed=3))
    code, captured, out, _ = run_cli(tmp_path, monkeypatch, capsys, path, "--no-figures")
    assert code == 0, captured.err
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert {"q_meas1", "q_meas2", "qd_meas1", "qd_meas2"} <= set(header)


BAD_SAMPLING = {
    "rate": ({"rate": 0.0}, "rate must be a positive number"),
    "rate_bool": ({"rate": True}, "rate must be a positive number"),
    "delay": ({"rate": 500.0, "delay_samples": -2}, "delay_samples must be an integer"),
    "delay_float": ({"rate": 500.0, "delay_samples": 1.0}, "delay_samples must be an integer"),
    "seed": ({"rate": 500.0, "seed": 2**64}, "seed must be an integer"),
    "noise": ({"rate": 500.0, "noise_q": -1.0}, "noise_q must be a non-negative"),
    "resolution": ({"rate": 500.0, "resolution": 0.0}, "resolution must be a positive"),
    "saturation": ({"rate": 500.0, "saturation": [1.0, NAN]}, "saturation must be a positive"),
}


@pytest.mark.parametrize("name", list(BAD_SAMPLING))
def test_bad_sampling_arguments(name):
    fields, message = BAD_SAMPLING[name]
    with pytest.raises(ValueError, match=message):
        Sampling(**fields)


@pytest.mark.parametrize("kwargs, message", [
    ({"control": Sampling(300.0)}, "control period 1/rate"),
    ({"control": Sampling(40.0)}, "output_dt"),
    ({"control": Sampling(500.0, saturation=(1.0, 2.0, 3.0))}, "saturation must be a number or 2 numbers"),
    ({"control": Sampling(500.0), "tau_max": 50.0}, "tau_max: a sampled-data run"),
    ({"control": {"rate": 500.0}}, "control must be a rrarm.sim.sampling.Sampling"),
])
def test_bad_control_to_simulate(kwargs, message):
    plant, _, controller, reference, _, _, _ = cases()["adaptive"]
    with pytest.raises(ValueError, match=message):
        simulate(plant, controller, reference, t_final=0.1, **kwargs)
