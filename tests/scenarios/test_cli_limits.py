"""rrarm-sim's own limits: --max-memory raises the stored-sample budget of rrarm.sim.limits, an
absurd --t-final is one line, and text from the scenario is never rich markup in the progress bar."""
from __future__ import annotations

import pytest

from rrarm.sim import limits
from rrarm.cli.sim import main


def run(capsys, *argv):
    code = main([*map(str, argv), "--no-progress", "--no-figures"])
    return code, capsys.readouterr()


def _threshold(path) -> float:
    """The horizon [s] at which a scenario's run reaches the default budget: stored columns
    (rrarm.sim.limits.stored_columns) x RUN_MEMORY_FACTOR x 8 bytes per stored sample."""
    import rrarm
    s = rrarm.load_scenario(path)
    cols = limits.stored_columns(s.build_plant(), s.build_controllers()["controller"], s.reference.build())
    return limits.MAX_MEMORY_MB * 2**20 / (8 * cols * limits.RUN_MEMORY_FACTOR) * s.simulation.output_dt


def test_memory_budget_refusal_names_the_flag_and_the_flag_raises_it(capsys, paths, tmp_path):
    """A horizon just past the default budget is refused in one line naming --max-memory; the same
    horizon loads with the flag at twice the default."""
    import rrarm
    path = paths.scenarios / "pd.yaml"
    t_final = round(_threshold(path) * 1.05)
    out = tmp_path / "out"
    code, io = run(capsys, path, "--out", out, "--t-final", t_final)
    assert code == 2, io.err
    lines = io.err.strip().splitlines()
    assert len(lines) == 1 and "--max-memory" in lines[0] and "Traceback" not in io.err, io.err
    assert not out.exists()
    rrarm.load_scenario(path, max_memory_mb=2 * limits.MAX_MEMORY_MB).with_horizon(t_final)   # no refusal


def test_default_budget_is_the_documented_constant(paths):
    """Without the flag the budget is limits.MAX_MEMORY_MB: 2 % under the threshold it computes
    loads, 2 % over it is refused."""
    import rrarm
    path = paths.scenarios / "pd.yaml"
    t_star, out_dt = _threshold(path), rrarm.load_scenario(path).simulation.output_dt
    rrarm.load_scenario(path).with_horizon(round(0.98 * t_star / out_dt) * out_dt)
    with pytest.raises(rrarm.ScenarioError, match="--max-memory"):
        rrarm.load_scenario(path).with_horizon(round(1.02 * t_star / out_dt) * out_dt)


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
    import io
    bar = _progress(True, 10, "run:[/x][s]")
    advance = bar.__enter__()
    try:
        advance(5)
        buf = io.StringIO()
        Console(file=buf, width=200).print(bar.bar)             # render: markup errors surface here
    finally:
        bar.__exit__(None, None, None)
    assert "run:[/x][s]" in buf.getvalue()                       # the name as written, nothing eaten
