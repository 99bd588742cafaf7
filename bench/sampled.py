"""Sampled-data PD: the largest stable K_D against the control rate, with 0, 1 and 2 periods of delay.

PD with gravity compensation on the paper's arm (K_P = 20, belief = truth) regulating q_d = (0.3,
0.5) from 1 mrad off, run by rrarm's sampled-data loop (rrarm.sim.sampled, RK4 of dt = 1 ms, 3 s):
the largest K_D (K_D I) whose run stays within 2 mrad and ends within 1 mrad, by bisection to
0.5 %, against the linearised loop H(q_d) e'' = -K_P e - K_D e' with the torque held (exact
zero-order hold by SciPy's expm, the delay line as extra states): the K_D at which the spectral
radius reaches 1, read off a fine grid (the upper end of its stable window; with a delay the window
has a lower end too, and at 25 Hz with a delay no K_D is stable).  Writes docs/figures/sampled_kd.png.
"""
from __future__ import annotations

import numpy as np

from ._common import ROOT, Section, markdown_table

ORDER = 45
RATES = (25.0, 50.0, 100.0, 200.0, 500.0, 1000.0)
DELAYS = (0, 1, 2)
Q_D, K_P, OFFSET = np.array([0.3, 0.5]), 20.0, 1e-3
FIGURE = ROOT / "docs" / "figures" / "sampled_kd.png"


def spectral_radius(H, T: float, delay: int, kd: float) -> float:
    import scipy.linalg
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 4))]])
    B = np.vstack([np.zeros((2, 2)), np.linalg.inv(H)])
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((2, 6))]]) * T)
    Phi, Gam, K = E[:4, :4], E[:4, 4:], np.hstack([K_P * np.eye(2), kd * np.eye(2)])
    size = 4 * (delay + 1)
    F = np.eye(size, k=-4)                   # the delay line shifts x_k, ..., x_(k-d) down
    F[:4, :] = 0.0
    F[:4, :4] = Phi
    F[:4, 4 * delay:4 * delay + 4] -= Gam @ K
    return float(np.abs(np.linalg.eigvals(F)).max())


def theory(H, rate: float, delay: int) -> tuple[float, float]:
    """The stable window (lowest, largest K_D) of the linearised loop on a fine log grid, (nan, nan)
    when no K_D stabilises it (a long delay against K_P's fast mode)."""
    grid = np.geomspace(1e-2, 1e4, 6001)
    stable = np.array([spectral_radius(H, 1.0 / rate, delay, kd) < 1.0 for kd in grid])
    if not stable.any():
        return float("nan"), float("nan")
    first = int(np.argmax(stable))
    last = first + (int(np.argmin(stable[first:])) if not stable[first:].all() else len(grid) - first) - 1
    return float(grid[first]), float(grid[last])


def measured(rate: float, delay: int, start: float) -> float:
    """The largest K_D of stable runs, bisected upwards from start (a K_D inside the linearised
    loop's window, itself checked by a run; nan when that run is not stable)."""
    from rrarm import ArmParameters
    from rrarm.control import PD
    from rrarm.sim.plants import ArmPlant
    from rrarm.sim.references import Setpoint
    from rrarm.sim.sampling import Sampling
    from rrarm.sim.simulate import SimulationDiverged, simulate
    plant = ArmPlant(ArmParameters(), q0=tuple(Q_D + [OFFSET, -OFFSET]), qd0=(0.0, 0.0))
    output_dt = max(0.02, 1.0 / rate)

    def stable(kd: float) -> bool:
        pd = PD(K_P * np.eye(2), kd * np.eye(2), True, ArmParameters())
        try:
            run = simulate(plant, pd, Setpoint(tuple(Q_D)), t_final=3.0 + 2 * output_dt, dt=1e-3, output_dt=output_dt,
                           compiled=False, control=Sampling(rate, delay_samples=delay))
        except SimulationDiverged:
            return False
        e = np.abs(run.e).max(axis=1)
        return e.max() <= 2 * OFFSET and e[-len(e) // 4:].max() < OFFSET

    lo, hi = start, 1e4
    if not np.isfinite(start) or not stable(lo):
        return float("nan")
    while hi / lo > 1.005:
        mid = float(np.sqrt(lo * hi))
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def figure(results: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for delay, color in zip(DELAYS, ("C0", "C1", "C3")):
        th = [results[(r, delay)][0] for r in RATES]      # nan (no stable K_D) is left out of the plot
        me = [results[(r, delay)][1] for r in RATES]
        ax.loglog(RATES, th, "-", color=color, label=f"linearised, {delay} period{'s' if delay != 1 else ''} of delay")
        ax.loglog(RATES, me, "o", color=color, label=f"sampled-data runs, delay {delay}")
    ax.set_xlabel("control rate [Hz]")
    ax.set_ylabel("largest stable K_D [N m s/rad]")
    ax.set_title("PD with gravity compensation on the RR arm, K_P = 20")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=110, metadata={"Software": None})
    plt.close(fig)


def run(args):
    from rrarm import RRArm
    H = RRArm().H(Q_D)
    rates = RATES[1::2] if args.quick else RATES
    results = {}
    for r in rates:
        for d in DELAYS:
            low, high = theory(H, r, d)
            results[(r, d)] = (high, measured(r, d, float(np.sqrt(low * high))))
    if not args.quick:
        figure(results)
    def cell(r, d):
        th, me = results[(r, d)]
        return "none stable" if np.isnan(th) and np.isnan(me) else f"{me:.3g} ({th:.3g})"

    rows = [[f"{r:g}", *(cell(r, d) for d in DELAYS)] for r in rates]
    table = markdown_table(["rate Hz", *(f"delay {d}: runs (linearised)" for d in DELAYS)], rows)
    ratio = [results[(r, 1)][1] / results[(r, 0)][1] for r in rates if np.isfinite(results[(r, 1)][1])]
    notes = [f"largest stable K_D [N m s/rad] of the sampled-data runs (bisection to 0.5 %) and of the linearised "
             f"loop; one period of delay lowers it to {min(ratio):.2f}-{max(ratio):.2f} of the undelayed value.",
             "without delay K_D T stays near 2 lambda_min(H) (the velocity loop's explicit limit): the largest "
             "stable gain grows in proportion to the rate.",
             f"none stable: with K_P = {K_P:g} no K_D stabilises the delayed loop at that rate (K_P's fast mode, "
             "lambda_min(H) small, against the delay); elsewhere the runs' bisection starts from the geometric "
             "middle of the linearised loop's stable window."]
    if not args.quick:
        notes.append(f"figure: {FIGURE.relative_to(ROOT)}")
    return [Section("Largest stable K_D of sampled PD (RR arm)", table, notes)]
