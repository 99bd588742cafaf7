"""The scenario loader's edges found by probing it as a hostile user would: numbers as YAML 1.2
reads them, explicit tags with values they cannot hold, and files that are not regular files."""
from __future__ import annotations

import os
import threading

import pytest

import rrarm
from rrfiles.yaml12 import YAMLRefused, load_mapping, load_yaml


@pytest.mark.parametrize("text, value", [
    ("1e-3", 0.001), ("1.0e3", 1000.0), ("-2E+2", -200.0), (".5", 0.5), ("3", 3), ("-3", -3), ("017", 17),
    ("0x10", 16), (".inf", float("inf")),
])
def test_numbers_read_as_yaml_1_2(text, value):
    assert load_yaml(f"a: {text}")["a"] == value


@pytest.mark.parametrize("text, value", [("1:30", "1:30"), ("1_0", "1_0"), ("'1e-3'", "1e-3"),
                                         ("yes", True)])          # booleans stay YAML 1.1's (only numbers change)
def test_not_numbers(text, value):
    got = load_yaml(f"a: {text}")["a"]
    assert got == value and type(got) is type(value)


def test_unquoted_exponent_is_a_number_in_a_scenario(tmp_path, paths):
    text = (paths.scenarios / "pd.yaml").read_text().replace("dt: 0.001", "dt: 1e-3")
    path = tmp_path / "pd.yaml"
    path.write_text(text)
    assert rrarm.load_scenario(path).simulation.dt == 0.001


@pytest.mark.parametrize("tagged", ['!!float "abc"', '!!float "1:x"', '!!int "abc"', '!!timestamp "abc"', "!!bool maybe"])
def test_a_tag_with_a_value_it_cannot_hold_is_one_line(tmp_path, tagged):
    path = tmp_path / "s.yaml"
    path.write_text(f"name: t\nsimulation:\n  t_final: {tagged}\n")
    with pytest.raises(YAMLRefused, match=r"line 3.*cannot be read as"):
        load_mapping(path)
    with pytest.raises(rrarm.ScenarioError) as info:
        rrarm.load_scenario(path)
    assert len(str(info.value).splitlines()) == 1 and str(path) in str(info.value)


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "f.yaml"
    os.mkfifo(fifo)
    result = {}
    worker = threading.Thread(target=lambda: result.setdefault("err", _refusal(fifo)), daemon=True)
    worker.start()
    worker.join(10)
    assert not worker.is_alive(), "load_scenario blocked on a FIFO"
    assert "not a regular file" in result["err"]


def _refusal(path) -> str:
    try:
        rrarm.load_scenario(path)
    except rrarm.ScenarioError as exc:
        return str(exc)
    return "loaded"
