"""MuJoCo as the plant: the cost of a control period (one Python call of the compiled controller) and rrarm's plant against MuJoCo's.

Per period of scenarios/mujoco_rr.yaml (Slotine-Li, rr, 1 kHz) and scenarios/mujoco_puma560.yaml's
adaptive controller (PUMA 560, 60 theta_hat, 500 Hz): the compiled controller step called from
Python (rrarm.sim.stepper.ControllerStepper.step), the sensor read (the sampled loop's measure
Function), one mj_step of MuJoCo, and the whole loop (rrarm.sim.mujoco_run: a run's wall time over
its periods, results included); against the same run on rrarm's compiled plant.  Also the
agreement of the two plants on the exact model (max |q_MuJoCo - q_rrarm| over the run) and the
figure of the PUMA scenario on both plants (docs/figures/mujoco_vs_rrarm.png).
"""
from __future__ import annotations

import time

import numpy as np

from ._common import ROOT, Candidate, Section, fmt_ns, markdown_table, time_calls

ORDER = 47
FIGURE = ROOT / "docs" / "figures" / "mujoco_vs_rrarm.png"
CASES = {"rr, Slotine-Li, 1 kHz": ("mujoco_rr.yaml", None), "PUMA 560, Slotine-Li (60 theta_hat), 500 Hz":
         ("mujoco_puma560.yaml", "adaptive")}


def _scenario(name: str, label, horizon: float):
    import rrarm
    s = rrarm.load_scenario(ROOT / "scenarios" / name)
    if label is not None:
        data = dict(s._data)
        data["controller"], data["compare"] = data["compare"][label], None
        data.pop("compare")
        data["expect"] = {}
        from rrarm.scenario.schema import parse_scenario
        s = parse_scenario(data, str(ROOT / "scenarios" / name))
    return s.with_horizon(horizon)


def _rrarm_plant(s):
    own = {k: v for k, v in s._data["plant"].items() if k in ("q0", "qd0")}
    return s.with_overrides({"plant": {"type": "arm", **own}}).with_horizon(s.simulation.t_final)


def _timed(fn, repeats: int) -> tuple[float, object]:
    best, out = None, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        t = time.perf_counter() - t0
        best = t if best is None or t < best else best
    return best, out


def per_period(name: str, label, horizon: float, repeats: int) -> dict:
    import mujoco

    import rrarm
    from rrarm.sim.mujoco_run import Sensor, twin_loop
    from rrarm.sim.stepper import ControllerStepper
    s = _scenario(name, label, horizon)
    plant, (controller,), reference = s.build_plant(), s.build_controllers().values(), s.build_reference()
    sim = s.simulation
    control = sim.control.build(plant)
    loop = twin_loop(plant, controller, reference, control, sim.dt, sim.output_dt)
    stepper, sensor = ControllerStepper(loop), Sensor(loop)
    model = plant.load(sim.dt)
    data = mujoco.MjData(model)
    q, qd = np.array(plant.q0) + 0.1, np.array(plant.qd0)
    calls = time_calls([Candidate("step", stepper.step, (0.0, q, qd)),
                        Candidate("sensor", sensor.read, (data.qpos, data.qvel, 1)),
                        Candidate("mj_step", mujoco.mj_step, (model, data))], repeats)
    rrarm.simulate(s)                                          # compile and warm up
    periods = int(round(horizon * control.rate))
    t_mj, mj = _timed(lambda: rrarm.simulate(s), max(1, repeats // 3))
    ours_s = _rrarm_plant(s)
    rrarm.simulate(ours_s)
    t_ours, ours = _timed(lambda: rrarm.simulate(ours_s), max(1, repeats // 3))
    return {**calls, "period": t_mj / periods * 1e9, "rrarm_period": t_ours / periods * 1e9,
            "m": loop.steps_per_period, "periods": periods, "integrator": mj.meta["integrator"],
            "dq": float(np.abs(mj.q - ours.q).max()) if mj.meta["integrator"] == "RK4" else None}


def figure(horizon: float) -> dict:
    """The PUMA scenario's two controllers on MuJoCo's plant and on rrarm's; {label: (mujoco, rrarm)}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import rrarm
    s = rrarm.load_scenario(ROOT / "scenarios" / "mujoco_puma560.yaml").with_horizon(horizon)
    mj, ours = rrarm.simulate(s), rrarm.simulate(_rrarm_plant(s))
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, color in zip(mj, ("C0", "C3")):
        ax.semilogy(mj[label].t, np.abs(mj[label].e).max(axis=1), "-", color=color, label=f"{label}, MuJoCo's plant")
        ax.semilogy(ours[label].t, np.abs(ours[label].e).max(axis=1), ":", color=color, label=f"{label}, rrarm's plant")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max_i |q_i - q_d,i| [rad]")
    ax.set_title("PUMA 560, same controllers: rrarm's model vs MuJoCo's\n(armature of joints 1-3, 2 kg payload)",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=110, metadata={"Software": None})
    plt.close(fig)
    late = lambda r: float(np.abs(r.e[r.t >= horizon - 5.0]).max())   # noqa: E731
    return {label: (late(mj[label]), late(ours[label])) for label in mj}


def run(args):
    horizon = 2.0 if args.quick else 10.0
    rows, results = [], {}
    for title, (name, label) in CASES.items():
        r = per_period(name, label, horizon, args.repeats)
        results[title] = r
        rows.append([title, r["m"], fmt_ns(r["step"]), fmt_ns(r["sensor"]), fmt_ns(r["mj_step"]),
                     fmt_ns(r["period"]), fmt_ns(r["rrarm_period"]), r["integrator"],
                     "—" if r["dq"] is None else f"{r['dq']:.1e}"])
    table = markdown_table(["case", "mj_step per period", "controller step ns", "sensor ns", "mj_step ns",
                            "MuJoCo loop ns/period", "rrarm loop ns/period", "integrator",
                            "max abs(q_MuJoCo - q_rrarm)"], rows)
    notes = [f"per call: median of {args.repeats} interleaved timeit repetitions; loop: the best of the runs of "
             f"{horizon:g} s (rrarm.simulate of the scenario, results included) over its periods; the rrarm loop "
             "is the same scenario on rrarm's compiled plant (no Python per period).",
             "max |q_MuJoCo - q_rrarm|: the exact model (scenarios/mujoco/rr.xml, MuJoCo's RK4) against rrarm's plant; "
             "the PUMA scenario's model has armature and a payload (not an agreement case)."]
    sections = [Section("MuJoCo as the plant: cost per control period", table, notes)]
    if not args.quick:
        late = figure(20.0)
        fig_rows = [[label, f"{a:.3g}", f"{b:.3g}"] for label, (a, b) in late.items()]
        sections.append(Section("PUMA 560: same controllers on MuJoCo's plant and rrarm's",
                                markdown_table(["controller", "max abs(e) 15-20 s, MuJoCo [rad]",
                                                "max abs(e) 15-20 s, rrarm [rad]"], fig_rows),
                                [f"scenarios/mujoco_puma560.yaml; figure: {FIGURE.relative_to(ROOT)}"]))
    return sections
