"""Identification of a 7-joint arm from 10^5 samples: least squares (OLS + WLS) and the consistent SDP.

The panda of example-robot-data (its URDF derived here with rrarm-derive --tip panda_hand into a
temporary folder), a Fourier trajectory of 10^5 samples (1 kHz, 100 s) with its exact
derivatives, torques from the robot's own inverse dynamics plus 1 % noise.  Timed (median of the
repetitions): the stacked regressor folded into its per-joint Gram factors
(rrarm.identify.regressor.compress, which calls Y_b_batch), OLS + WLS on them, the whole least-squares path, and the SDP
(rrarm.identify.consistent.solve: cvxpy's compilation and Clarabel).  Targets: least squares under
2 s, the SDP under 30 s.
"""
from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from ._common import ROOT, Section, markdown_table

ORDER = 60
SAMPLES = 100_000
QUICK_SAMPLES = 20_000


def _panda(folder: Path):
    sys.path.insert(0, str(ROOT))
    from derive.cli import main as derive
    from tests.identify.mujoco_models import PANDA_TIP, panda_urdf
    urdf = panda_urdf(folder / "panda.urdf")
    if derive([str(urdf), "--tip", PANDA_TIP, "--out", str(folder / "generated")]) != 0:
        raise RuntimeError("rrarm-derive failed on the panda")
    import rrarm
    return rrarm.Robot.load(str(folder / "generated"))


def _data(robot, samples: int):
    import numpy as np

    from rrarm.identify import Measurements
    from tests.identify.conftest import fourier
    t, q, qd, qdd = fourier(robot.n, 0, 10.0, 5, 100.0 / samples, 10, 0.4)
    tau = robot.inverse_dynamics_batch(q, qd, qdd)
    sigma = 0.01 * np.sqrt(np.mean(tau ** 2, axis=0)) + 1e-3
    tau = tau + sigma * np.random.default_rng(1).normal(size=tau.shape)
    return Measurements(t, q, tau, qd, qdd)


def run(args):
    from rrarm.identify import consistent
    from rrarm.identify.least_squares import ordinary, weighted
    from rrarm.identify.regressor import Layout, compress
    samples = QUICK_SAMPLES if args.quick else SAMPLES
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        robot = _panda(Path(tmp))
        meas = _data(robot, samples)
        layout = Layout(robot)
        compress(layout, meas)                             # warm: the native module loaded
        times = {"compress": [], "ols_wls": [], "ls": [], "sdp": []}
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            comp = compress(layout, meas)
            t1 = time.perf_counter()
            ols = ordinary(comp, layout.names)
            wls = weighted(comp, layout.names, ols)
            t2 = time.perf_counter()
            times["compress"].append(t1 - t0)
            times["ols_wls"].append(t2 - t1)
            times["ls"].append(t2 - t0)
        for _ in range(min(args.repeats, 3)):
            t0 = time.perf_counter()
            cons = consistent.solve(robot, wls.R, wls.z)
            times["sdp"].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    rows = [
        ["regressor folded into Gram factors (Y_b_batch + dsyrk)", f"{med['compress']:.3f}", ""],
        ["OLS + WLS on the factors (estimates, standard errors, cond)", f"{med['ols_wls']:.4f}", ""],
        ["least squares, whole path", f"{med['ls']:.3f}", "< 2 s"],
        [f"consistent SDP (cvxpy + {cons.solver})", f"{med['sdp']:.3f}", "< 30 s"],
    ]
    table = markdown_table(["panda, 7 joints, %d samples, %d parameters" % (samples, layout.size), "s", "target"], rows)
    notes = [f"condition number {ols.condition:.4g}; smallest pseudo-inertia eigenvalue of the SDP's estimate "
             f"{cons.min_eigenvalues.min():.3g}",
             f"medians of {args.repeats} (least squares) and {min(args.repeats, 3)} (SDP) repetitions; "
             f"load average {load:.1f} on {os.cpu_count()} cores at the start (the machine is shared)"]
    return [Section("Identification: least squares and the consistent SDP", table, notes)]
