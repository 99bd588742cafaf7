"""rrarm.cli.collector: the command's collector thresholds are set for its duration and restored
after (also when it raises), and only the console entry point freezes the surviving objects --
main(), which tests and other callers use, leaves the collector as it found it."""
from __future__ import annotations

import gc
import json

import pytest

from rrarm.cli import collector, sim


def test_few_collections_sets_and_restores_the_thresholds():
    before = gc.get_threshold()
    with collector.few_collections():
        assert gc.get_threshold() == collector.COMMAND_THRESHOLD != before
    assert gc.get_threshold() == before
    with pytest.raises(RuntimeError), collector.few_collections():
        raise RuntimeError("a bug in the command")
    assert gc.get_threshold() == before


def test_only_the_console_entry_freezes(monkeypatch, capsys):
    frozen = []
    monkeypatch.setattr(gc, "freeze", lambda: frozen.append(gc.get_threshold()))
    monkeypatch.setattr("sys.argv", ["rrarm-sim", "--schema"])
    before = gc.get_threshold()
    assert sim.main(["--schema"]) == 0 and frozen == []
    assert gc.get_threshold() == before
    capsys.readouterr()
    assert sim.command() == 0
    assert "properties" in json.loads(capsys.readouterr().out)        # it ran main() on sys.argv
    # Frozen under the command's thresholds, before the default ones come back (restored first,
    # their first-generation threshold would collect everything the command made at once).
    assert frozen == [collector.COMMAND_THRESHOLD] and gc.get_threshold() == before
