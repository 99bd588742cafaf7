"""docs/tuning.md's commands work as written: every `rrarm-tune` line of its first sh block runs
(in a scratch folder, the repository's scenarios/), and what §5 quotes about the written
scenario -- the check line, the divergence of gains tuned on eq. 25 -- is what the command says."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from rrarm.cli.tune import main

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "tuning.md").read_text()


def _commands() -> list[list[str]]:
    block = re.search(r"```sh\n(.*?)```", DOC, re.S).group(1)
    lines = [ln.split("#", 1)[0].strip() for ln in block.splitlines()]
    return [shlex.split(ln)[1:] for ln in lines if ln.startswith("rrarm-tune")]


def _run(capsys, argv) -> tuple[int, str]:
    argv = [str(ROOT / a) if a.startswith("scenarios/") else a for a in argv]
    code = main(argv)
    return code, capsys.readouterr().err


@pytest.mark.parametrize("argv", _commands(), ids=" ".join)
def test_the_commands_of_the_doc_run(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, err = _run(capsys, argv)
    assert code == 0, err
    if "--write" in argv:
        quoted = re.search(r"\n(checked: .*)\n", DOC).group(1)
        assert err.strip().splitlines()[-1] == quoted.replace("pid_tuned.yaml", argv[argv.index("--write") + 1])


def test_the_quoted_divergence(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    quoted = re.search(r"`--write: pid_tuned\.yaml simulated over its 400 s: simulation diverged at t\s*= (\S+) s", DOC)
    code, err = _run(capsys, ["--plant", "linear", "--scenario", "scenarios/pid.yaml", "--write", "pid_tuned.yaml"])
    assert code == 3
    assert f"error: --write: pid_tuned.yaml simulated over its 400 s: simulation diverged at t = {quoted.group(1)} s" in err
    assert list(tmp_path.iterdir()) == []
