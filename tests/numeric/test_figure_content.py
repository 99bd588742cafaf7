"""What a reader of the paper needs from every figure of every shipped scenario, checked without
pixels on short runs: every axis has data, every axis label carries a unit, titles are words (no
metric paths), zoom windows lie inside the run, a plant's padding axis is not drawn; and the
pieces behind them: the zoom windows of long runs, the command r of pulse runs (timeseries.csv),
the grouping of a spatial robot's 60 parameters, the units of theta and of det J."""
from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import yaml

import rrarm
from rrarm.analysis import plots, windows
from rrarm.analysis.report import write_timeseries
from rrarm.analysis.run_robot import det_J_unit
from rrarm.analysis.units import theta_units, unit_text
from rrarm.scenario.runner import run_scenario

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.yaml") if not p.name.startswith("sweep_"))
HORIZON = 8.0                   # s: short, and >= 500 samples (the loops compiled for the scenario tests)
UNIT = re.compile(r"\(([^()]+)\)\s*$")
PATH = re.compile(r"\b\w+(\.\w+){2,}\b")          # a metric path such as controllers.mrac.iae


def short_results(path: Path) -> dict:
    scenario = rrarm.load_scenario(path)
    return run_scenario(scenario.with_horizon(min(scenario.simulation.t_final, HORIZON)))


@pytest.fixture(scope="module")
def figures_of():
    """{scenario stem: (results, {figure name: Figure})}, built once per scenario."""
    cache = {}

    def build(path: Path):
        if path.stem not in cache:
            results = short_results(path)
            figs = {f"{label}/{name}": fig for label, r in results.items() for name, fig in plots.figures_for(r).items()}
            if len(results) > 1:
                figs["compare_q1.png"] = plots.compare_q1(results)
            cache[path.stem] = (results, figs)
        return cache[path.stem]
    return build


def has_data(ax) -> bool:
    for artist in ax.lines:
        x, y = (np.asarray(v, float) for v in artist.get_data())
        if np.count_nonzero(np.isfinite(x) & np.isfinite(y)) >= 2:
            return True
    return bool(ax.images or ax.collections)


def visible_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_axis_has_data_a_unit_and_words_for_titles(path, figures_of):
    results, figs = figures_of(path)
    assert figs
    for name, fig in figs.items():
        texts = [fig._suptitle.get_text() if fig._suptitle else ""]
        for ax in visible_axes(fig):
            where = f"{path.stem}: {name}, axes {ax.get_ylabel()!r}"
            assert has_data(ax), f"{where}: no data drawn"
            assert UNIT.search(ax.get_ylabel()), f"{where}: the y label has no unit"
            if ax.get_xlabel():
                assert UNIT.search(ax.get_xlabel()), f"{where}: the x label {ax.get_xlabel()!r} has no unit"
            texts.append(ax.get_title())
        for text in texts:
            assert not PATH.search(text), f"{path.stem}: {name}: title {text!r} reads like a metric path"


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_time_axes_stay_inside_the_run(path, figures_of):
    results, figs = figures_of(path)
    first = next(iter(results.values()))
    t0, t1 = float(first.t[0]), float(first.t[-1])
    zoomed = 0
    for name, fig in figs.items():
        for ax in visible_axes(fig):
            if ax.get_xlabel() != "t (s)" or ax.get_autoscalex_on():
                continue                          # autoscaled axes: matplotlib's margins; zooms set limits
            lo, hi = ax.get_xlim()
            assert t0 <= lo < hi <= t1, f"{path.stem}: {name}: window {lo}-{hi} s outside the run {t0}-{t1} s"
            zoomed += 1
    assert zoomed >= (1 if len(results) > 1 else 0)      # a comparison's zoom is among them


# One scenario of each kind of figure (drawing them all would double this module's time): pulses
# and reference inputs, the mass-spring, a wall, a prismatic joint, three links, a spatial path and
# a pose, the PUMA's grouped estimates and base errors, a comparison.
LAYOUT = [ROOT / "scenarios" / f"{name}.yaml" for name in (
    "mrac", "force", "force_wall_planar3", "rp_computed_torque", "planar3_adaptive", "opspace_elbow3",
    "opspace_puma560", "puma560_mrac", "compare")]


def layout_problems(fig) -> list[str]:
    """Texts that leave the figure, and axes whose tick labels, labels or title run into another
    axes' box."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw_without_rendering()
    box, outer = fig.get_tightbbox(renderer), fig.bbox     # inches, pixels
    problems = []
    if box.x0 < -0.01 or box.y0 < -0.01 or box.x1 * fig.dpi > outer.x1 + 1 or box.y1 * fig.dpi > outer.y1 + 1:
        problems.append(f"a text leaves the figure ({box} in vs {outer} px)")
    shown = visible_axes(fig)
    for ax in shown:
        own = ax.get_tightbbox(renderer)
        problems += [f"the labels of {ax.get_ylabel()!r} run into {other.get_ylabel()!r}"
                     for other in shown if other is not ax and own.overlaps(other.bbox)]
    return problems


@pytest.mark.parametrize("path", LAYOUT, ids=[p.stem for p in LAYOUT])
def test_nothing_is_clipped_and_no_labels_run_into_another_axes(path, figures_of):
    # The layout is fixed margins (rrarm.analysis.figure_layout), not a layout engine: every text
    # must still end inside the figure, and each axes with its tick labels, labels and title must
    # keep out of every other axes' box.
    _, figs = figures_of(path)
    for name, fig in figs.items():
        assert not layout_problems(fig), f"{path.stem}: {name}: {layout_problems(fig)}"


def test_a_label_longer_than_its_panel_is_a_layout_problem():
    from rrarm.analysis.figure_layout import grid
    fig, axes = grid(2, 1, "broken")
    for ax in axes:
        ax.plot([0, 1], [0, 1])
    axes[1].set_ylabel("a label far too long for a panel of this height to hold it (m)")
    assert any("run into" in p for p in layout_problems(fig))
    axes[1].set_ylabel("short (m)")
    assert not layout_problems(fig)


def test_the_mass_spring_shows_one_axis_in_metres(figures_of):
    results, figs = figures_of(ROOT / "scenarios" / "force.yaml")
    errors = figs["controller/tracking_errors.png"]
    assert [ax.get_ylabel() for ax in errors.axes] == ["e1 = q1 - q_d1 (m)", "edot1 (m/s)"]
    assert [ax.get_ylabel() for ax in figs["controller/torques.png"].axes] == ["tau1 (N)"]
    metrics = results["controller"].metrics()
    assert len(metrics["joints"]) == 1


# -- zoom windows ---------------------------------------------------------------------------------
def run_like(t_final: float, reference, events=()):
    t = np.linspace(0.0, t_final, int(round(t_final / 0.01)) + 1)
    return SimpleNamespace(t=t, meta={"reference": reference}, events=tuple(events), name="run")


def test_a_long_sinusoid_run_is_zoomed_into_its_first_and_last_periods():
    from rrarm.sim.references import Sinusoid
    ref = Sinusoid()                                  # eq. 23: periods 5 s and 4 s
    long = windows.periodic_windows(run_like(400.0, ref))
    assert long == [(0.0, 15.0), (385.0, 400.0)]      # three of the longest period, 5 s
    assert windows.periodic_windows(run_like(40.0, ref)) == []     # 8 periods: whole run readable


def test_the_comparison_zooms_into_the_compared_switches_or_the_grasp():
    from rrarm.sim.references import Pulse, PulseTrains
    pulses = PulseTrains(Pulse(0.0, 12.5, 100.0, 50.0, 0.0), Pulse(0.0, -12.5, 100.0, 50.0, 10.0))
    # The paper's Figs. 12-14: switches of r1 at 200 s and r2 at 210 s, 195-230 s.
    assert windows.comparison_window({"a": run_like(400.0, pulses)}) == pytest.approx((195.0, 230.0))
    # A 40 s run of the same trains: a window around switches it has, inside it.
    lo, hi = windows.comparison_window({"a": run_like(40.0, pulses)})
    assert 0.0 <= lo < hi <= 40.0 and any(lo <= s <= hi for s in (0.0, 10.0))
    # No pulses, a grasp at 20 s of 40 s (puma560_adaptive): around the grasp.
    from rrarm.sim.references import Sinusoid
    grasp = SimpleNamespace(time=20.0)
    lo, hi = windows.comparison_window({"a": run_like(40.0, Sinusoid(), [grasp])})
    assert 0.0 <= lo < 20.0 < hi <= 40.0
    # The window the figure used before (fixed 195-230 s) holds no sample of a 40 s run.
    t = run_like(40.0, pulses).t
    assert not np.any((t >= 195.0) & (t <= 230.0))


# -- r of pulse runs in timeseries.csv ---------------------------------------------------------------
def pulse(t, low, high, period, width, delay):
    """An independent square pulse train (docs/design.md §3, Fig. 4): high on [delay + k period,
    delay + k period + width), low otherwise."""
    on = (t >= delay) & (np.mod(t - delay, period) < width)
    return np.where(on, high, low)


@pytest.mark.parametrize("name", ["mrac", "compare_linear", "planar3_mrac"])
def test_pulse_runs_write_their_commands_r(name, tmp_path):
    path = ROOT / "scenarios" / f"{name}.yaml"
    spec = yaml.safe_load(path.read_text())["reference"]
    results = short_results(path)
    write_timeseries(results, tmp_path / "timeseries.csv")
    frame = pd.read_csv(tmp_path / "timeseries.csv")
    trains = sorted(k for k in spec if re.fullmatch(r"r\d+", k))
    assert trains and [c for c in frame.columns if re.fullmatch(r"r\d+", c)] == trains
    t = frame["t"].to_numpy()
    for key in trains:
        p = {"low": 0.0, "delay": 0.0, **spec[key]}
        assert frame[key].to_numpy() == pytest.approx(pulse(t, p["low"], p["high"], p["period"], p["width"], p["delay"]))


def test_a_sinusoid_run_has_no_r_columns(tmp_path):
    results = short_results(ROOT / "scenarios" / "adaptive.yaml")
    write_timeseries(results, tmp_path / "timeseries.csv")
    assert not [c for c in pd.read_csv(tmp_path / "timeseries.csv").columns if re.fullmatch(r"r\d+", c)]


# -- a spatial robot's parameters ---------------------------------------------------------------------
def test_the_puma_estimates_are_grouped_per_link_and_unit(figures_of):
    _, figs = figures_of(ROOT / "scenarios" / "puma560_mrac.yaml")
    fig = figs["controller/theta_hat.png"]
    shown = visible_axes(fig)
    assert len(shown) == 6 * 3                    # 6 links x (mass, first moments, inertia)
    counts = sorted(len(ax.lines) for ax in shown)
    # each panel: estimate and truth of its 1, 3 or 6 parameters
    assert counts == [2] * 6 + [6] * 6 + [12] * 6
    width, height = fig.get_size_inches() * plots.DPI
    assert height < 2000 and width < 2000


# -- units ---------------------------------------------------------------------------------------------
def test_units_of_eq_22_and_of_the_friction_worked_out_by_hand():
    rr = rrarm.Robot.load("rr")
    # theta1..6 = m1 lc1^2, m2 L1^2, m2 lc2^2, m2 L1 lc2, I1, I2: kg m^2; theta7..9 = m l g: N m.
    assert theta_units(rr, 11) == ["kg m^2"] * 6 + ["N m"] * 3 + ["N m s"] * 2
    rp = rrarm.Robot.load("rp")                   # a prismatic second joint: its friction in N s/m
    assert theta_units(rp, 8) == ["kg", "kg m", "kg m^2"] * 2 + ["N m s", "N s/m"]
    assert unit_text((0, 1, -2)) == "m/s^2" and unit_text((0, 0, 0)) == "-"


@pytest.mark.parametrize("name, power", [("rr", 2), ("rp", 1), ("planar3", 2)])
def test_the_unit_of_det_J_is_how_it_scales_with_the_lengths(name, power):
    # Independent of the unit rule: every length k times larger (links, and a prismatic joint's
    # travel) makes det J k^power times larger.
    robot = rrarm.Robot.load(name)
    result = SimpleNamespace(meta={"robot": name}, q=np.zeros((1, robot.n)))
    expected = "m" if power == 1 else f"m^{power}"
    assert det_J_unit(result) == expected
    from rrarm.model.generated import load_function
    J = load_function("task_J", robot.folder)
    rng = np.random.default_rng(3)
    q = rng.uniform(0.3, 1.2, robot.n)
    p = np.array([robot.defaults[k] for k in robot.parameter_names], float)
    k = 1.7
    lengths = [i for i, nm in enumerate(robot.parameter_names) if re.fullmatch(r"(L|lc)\d+", nm)]
    p_k, q_k = p.copy(), q.copy()
    p_k[lengths] *= k
    q_k[[i for i, kind in enumerate(robot.joint_types) if kind == "prismatic"]] *= k
    ratio = np.linalg.det(np.asarray(J(q_k, p_k))) / np.linalg.det(np.asarray(J(q, p)))
    assert math.isclose(ratio, k ** power, rel_tol=1e-9)


def test_a_force_profile_is_not_zoomed_as_if_periodic():
    # force.yaml's profile holds a 0.5 s sine between 14 and 24 s of a 28 s run: not a period of the run
    scenario = rrarm.load_scenario(ROOT / "scenarios" / "force.yaml")
    reference = scenario.reference.build()
    assert any(seconds == 0.5 for _, seconds, _ in reference.time_scales())
    assert windows.period_of(run_like(28.0, reference)) is None
    assert windows.periodic_windows(run_like(28.0, reference)) == []
