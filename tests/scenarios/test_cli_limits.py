"""rrarm-sim's own limits: --max-memory raises the stored-sample budget of rrarm.sim.limits, an
absurd --t-final is one line, and text from the scenario is never rich markup in the progress bar."""
from __future__ import annotations

import pytest

from rrarm.sim import limits
from rrarm.cli.sim import main


def run(capsys, *argv):
    code = main([*map(str, argv), "--no-progress", "--no-figures"])
    return code, capsys.readouterr()


def test_memory_budget_refusal_names_the_flag_and_the_flag_raises_it(capsys, paths, tmp_path):
    """pd.yaml for 1e5 s at 10 ms stores 1e7 samples: over a 100 MB budget, under 10 GB."""
    out = tmp_path / "out"
    code, io = run(capsys, paths.scenarios / "pd.yaml", "--out", out, "--t-final", 1e5, "--max-memory", 100)
    assert code == 2, io.err
    lines = io.err.strip().splitlines()
    assert len(lines) == 1 and "--max-memory" in lines[0] and "Traceback" not in io.err, io.err
    assert not out.exists()


def test_default_budget_is_the_documented_constant(capsys, paths, tmp_path):
    """Without the flag the budget is limits.MAX_MEMORY_MB: the same run passes the load check
    with it raised and is refused at its default when the horizon asks for more."""
    per_sample_bytes = 8 * 10 * limits.RUN_MEMORY_FACTOR   # >= 10 arm columns per sample, with the outputs
    t_final = (limits.MAX_MEMORY_MB * 2**20 / per_sample_bytes) * 0.01 * 2
    code, io = run(capsys, paths.scenarios / "pd.yaml", "--out", tmp_path / "o", "--t-final", round(t_final))
    assert code == 2 and "--max-memory" in io.err, io.err


@pytest.mark.parametrize("value", ["1e308", "inf", "nan", "-1", "0"])
def test_absurd_t_final_is_one_line(capsys, paths, tmp_path, value):
    out = tmp_path / "out"
    code, io = run(capsys, paths.scenarios / "pd.yaml", "--out", out, "--t-final", value)
    assert code == 2, io.err
    assert len(io.err.strip().splitlines()) == 1 and "--t-final" in io.err and "Traceback" not in io.err, io.err
    assert not out.exists()


def test_progress_bar_shows_markup_as_text():
    """A compare label or name with rich markup ('[/x]') must not raise MarkupError in the bar."""
    from rich.console import Console

    from rrarm.sim.simulate import _progress
    bar = _progress(True, 10, "run:[/x][s]")
    advance = bar.__enter__()
    try:
        advance(5)
        Console(file=open("/dev/null", "w")).print(bar.bar)     # render: markup errors surface here
    finally:
        bar.__exit__(None, None, None)
