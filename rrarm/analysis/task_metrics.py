"""Task-space, force and singularity numbers of a run (operational-space and force controllers),
merged into rrarm.analysis.metrics.metrics() -- so into metrics.json and SimResult.metrics() -- when the
run has the signals.  Runs of joint-space controllers get nothing from here.

Notation as rrarm.analysis.metrics: samples t_k, T = t_{N-1} - t_0, integrals are trapezoid sums;
settled = samples with t_k >= settled_from (rrarm.analysis.metrics: 10 % of the horizon after the later
of t_0 and the desired signal's last step, so never on a step of f_d or x_d).

- ``task_space`` (signals x and desired x_d): per axis iae = int |x_e,i| dt, rms_x_e,
  max_abs_x_e, max_abs_x_e_settled [m], x_e = x - x_d; and over both axes max_abs_x_e_settled
  and max_norm_x_e_settled = max_k |x_e(t_k)|_2.
- ``force`` (signals f_e and desired f_d): max_abs_force_error, max_abs_force_error_settled,
  rms_force_error, final_force_error [N], f_e - f_d; final_force and final_desired_force.
- ``singularity`` (signals det_J and mu2 of the controller): min_abs_det_J and the time
  of that minimum; min_singularity_margin = min |det J| / scale (docs/design.md §6: rr and planar3
  min |sin q2|; the scale from the run's robot's manifest and the plant's lengths); damped_time
  [s] = the time with mu2 > 0 (the damped least-squares band), damped_fraction = damped_time / T,
  first_damped_time (None if never), max_mu = sqrt(max mu2) [m].
- ``mass_estimate`` (state m_hat, 1-DOF force control on mass_spring, p = (m, k_e)): final
  estimate, true m, rel_error = |m_hat - m| / m.
"""
from __future__ import annotations

import numpy as np

from rrarm.analysis.run_robot import plant_parameters, robot_of
from rrarm.analysis.samples import time_eps
from rrarm.model.workspace import det_scale_of


def _integral(t, y):
    return np.trapezoid(y, t, axis=0) if len(t) > 1 else np.zeros(np.shape(y)[1:])


def task_metrics(result, settled_from: float) -> dict:
    """The numbers above; settled_from: the first time of the settled samples (metrics' settled_from)."""
    t = result.t
    T = float(t[-1] - t[0])
    late = t >= settled_from - time_eps(t)
    out = {}
    x_e = result.x_e
    if x_e is not None:
        rms = np.sqrt(_integral(t, x_e**2) / T) if T > 0 else np.abs(x_e[0])
        iae = _integral(t, np.abs(x_e))
        axes = []
        for i in range(x_e.shape[1]):
            axes.append({"iae": float(iae[i]), "rms_x_e": float(rms[i]), "max_abs_x_e": float(np.abs(x_e[:, i]).max()),
                         "max_abs_x_e_settled": float(np.abs(x_e[late, i]).max()) if late.any() else None})
        out["task_space"] = {
            "axes": axes,
            "max_abs_x_e_settled": float(np.abs(x_e[late]).max()) if late.any() else None,
            "max_norm_x_e_settled": float(np.linalg.norm(x_e[late], axis=1).max()) if late.any() else None}
    fe = result.force_error
    if fe is not None:
        out["force"] = {
            "max_abs_force_error": float(np.abs(fe).max()),
            "max_abs_force_error_settled": float(np.abs(fe[late]).max()) if late.any() else None,
            "rms_force_error": float(np.sqrt(_integral(t, fe**2) / T)) if T > 0 else float(abs(fe[0])),
            "final_force_error": float(fe[-1]),
            "final_force": float(result.signals["f_e"][-1]),
            "final_desired_force": float(result.desired["f_d"][-1])}
    if "det_J" in result.signals and "mu2" in result.signals:
        det, mu2 = np.abs(result.signals["det_J"]), result.signals["mu2"]
        k = int(np.argmin(det))
        damped = mu2 > 0
        # time in the band: the samples' share of the horizon (each sample stands for its interval)
        dt = np.diff(t, append=t[-1])
        scale = _det_scale(result)
        out["singularity"] = {
            "min_abs_det_J": float(det[k]), "min_abs_det_J_time": float(t[k]),
            "min_singularity_margin": float(det[k] / scale) if scale else None,
            "damped_time": float(dt[damped].sum()), "damped_fraction": float(dt[damped].sum() / T) if T > 0 else 0.0,
            "first_damped_time": float(t[np.argmax(damped)]) if damped.any() else None,
            "max_mu": float(np.sqrt(mu2.max()))}
    truth = plant_mass(result)                     # the plant's true m and k_e, when its p holds them
    if "m_hat" in result.xc_names and truth is not None:
        m_hat, m = float(result.state("m_hat")[-1]), float(truth[0][-1])
        out["mass_estimate"] = {"final": m_hat, "true": m, "rel_error": abs(m_hat - m) / m}
    if "a_hat" in result.xc_names and truth is not None and truth[1] is not None:
        a_hat, a = float(result.state("a_hat")[-1]), float(truth[0][-1] / truth[1][-1])
        out["mass_stiffness_ratio_estimate"] = {"final": a_hat, "true": a, "rel_error": abs(a_hat - a) / a}
    return out


def plant_mass(result) -> tuple | None:
    """(m, k_e) over the run's samples from its p, when the plant's parameters (meta
    'parameter_names') include a mass m (k_e None without a stiffness); None otherwise."""
    names = list(result.meta.get("parameter_names") or ())
    if "m" not in names:
        return None
    p = np.asarray(result.p)
    return p[:, names.index("m")], (p[:, names.index("k_e")] if "k_e" in names else None)


def _det_scale(result) -> float | None:
    """The product of the manifest's det_scale lengths (rr: L1 L2) at the plant's final parameters,
    None when the run's robot or its task coordinates are unknown."""
    robot = robot_of(result)
    task = robot.manifest.get("task", {}) if robot is not None else {}
    p = plant_parameters(result, robot) if robot is not None else None
    if "det_scale" not in task or p is None:
        return None
    return det_scale_of(task, dict(zip(robot.parameter_names, p[-1])))
