"""rrarm-sim --animate on every shipped scenario (short horizons): a GIF per run of an arm, with one
frame per stored sample, and one warning line per run without one; the animation is drawn on a
preview of the run's first samples before the run, so a drawing that fails costs no simulation."""
from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
import yaml
from PIL import Image

from rrarm.cli.sim import main

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted(p for p in (ROOT / "scenarios").glob("*.yaml") if not p.name.startswith("sweep_"))


def short_horizon(path: Path) -> float:
    """500 output samples (or the whole run, if shorter): one chunk of the compiled loop, the same
    structure as the scenario-file tests' longer runs, so nothing is compiled for this test
    alone.  Events after it are dropped (rrarm-sim --t-final)."""
    import rrarm
    sim = rrarm.load_scenario(path).simulation
    return min(float(sim.t_final), round(500 * float(sim.output_dt), 9))


def _run(*argv) -> tuple[int, str]:
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        code = main([str(a) for a in argv])
    return code, err.getvalue()


# Every scenario's drawing, at 20 frames instead of MAX_FRAMES: each frame is drawn by the same
# render(); the full frame count is tests/numeric/test_animation.py's and tests/scenarios/test_cli_animate.py's.
FRAMES = 20


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_animate_every_shipped_scenario(path, tmp_path, monkeypatch):
    from rrarm.analysis import animation
    robot, _, fps = animation.write_animation.__defaults__
    monkeypatch.setattr(animation.write_animation, "__defaults__", (robot, FRAMES, fps))
    data = yaml.safe_load(path.read_text())
    plant = (data.get("plant") or {}).get("type", "rr_arm")
    labels = list(data["compare"]) if data.get("compare") else ["controller"]
    t_final = short_horizon(path)
    code, err = _run(path, "--out", tmp_path / "out", "--t-final", t_final, "--animate", "--no-figures",
                     "--no-progress")
    assert code == 0, err
    assert "Traceback" not in err
    gifs = sorted(p.name for p in (tmp_path / "out").glob("*.gif"))
    if "arm" in plant or plant == "mujoco":          # a MuJoCo plant is the scenario's arm
        expected = ["animation.gif"] if len(labels) == 1 else sorted(f"{label}_animation.gif" for label in labels)
        assert gifs == expected
        n_samples = len(__import__("pandas").read_csv(tmp_path / "out" / "timeseries.csv", usecols=["t"]))
        for name in gifs:
            with Image.open(tmp_path / "out" / name) as im:
                assert im.n_frames == min(n_samples, FRAMES)
    else:
        assert gifs == []
        warned = [ln for ln in err.splitlines() if "has no arm to draw" in ln]
        assert len(warned) == len(labels), err                    # once per run, not twice


def test_a_drawing_that_fails_fails_before_the_run(tmp_path, monkeypatch, paths):
    """Broken variant: write_animation raising on every call -- the error comes out of the preview
    (3 samples simulated, nothing compiled) before the 2 s run, and nothing is left beside --out."""
    import rrarm.analysis.animation as animation
    import rrarm.scenario.runner as runner
    runs = []
    original = runner.simulate_loop

    def recording(*args, **kw):
        runs.append((kw["t_final"], kw["compiled"]))
        return original(*args, **kw)

    def broken(*a, **kw):
        raise ValueError("cannot draw")

    monkeypatch.setattr(runner, "simulate_loop", recording)
    monkeypatch.setattr(animation, "write_animation", broken)
    with pytest.raises(ValueError, match="cannot draw"):
        _run(paths.scenarios / "computed_torque.yaml", "--out", tmp_path / "out", "--t-final", "2.0", "--animate",
             "--no-figures", "--no-progress")
    assert runs == [(pytest.approx(0.03), False)]                 # 3 samples of output_dt 0.01, not 2 s
    assert list(tmp_path.iterdir()) == []


def test_the_preview_keeps_the_events_in_order(paths):
    """rrarm.scenario.preview: events on the first samples, ties and t = 0 kept; the preview's
    metrics have the run's segments (compared with the real run's on a short horizon)."""
    import rrarm
    from rrarm.scenario.preview import preview, run_preview
    scenario = rrarm.load_scenario(paths.scenarios / "payload.yaml")
    events = [e.model_copy(update={"time": t}) for e, t in zip(scenario.events * 3, (0.0, 0.5, 0.5))]
    scenario = scenario.model_copy(update={"events": events}).with_horizon(1.0)
    short = preview(scenario)
    out_dt = scenario.simulation.output_dt
    assert [e.time for e in short.events] == [0.0, out_dt, out_dt]
    assert short.simulation.t_final == pytest.approx(4 * out_dt)
    real, seen = rrarm.simulate(scenario), run_preview(scenario)
    assert list(seen) == list(real) == list(scenario.compare)
    for label in real:
        a, b = real[label].metrics(), seen[label].metrics()
        assert [s["label"] for s in b["segments"]] == [s["label"] for s in a["segments"]] and len(a["segments"]) == 2
        assert sorted(b) == sorted(a)
