"""What rrarm-identify writes (docs/identification.md "Outputs"): parameters.json, the validation
on a second trajectory (RMS torque error per joint, a figure of measured vs predicted torque) and
an adaptive scenario started from the identified theta."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from rrarm.identify.data import Measurements
from rrarm.identify.estimate import Identification
from rrarm.identify.consistent import scales
from rrarm.identify.standard import of_parameters

ESTIMATES = ("ols", "wls", "consistent")


def rms_errors(result: Identification, meas: Measurements) -> dict[str, list[float]]:
    """Per estimate, the RMS of measured - predicted torque per joint."""
    return {name: [float(v) for v in np.sqrt(np.mean((meas.tau - result.predict(meas, name)) ** 2, axis=0))]
            for name in ESTIMATES}


def parameters_document(result: Identification, validation: dict | None = None) -> dict:
    layout, ols, wls, cons = result.layout, result.ols, result.wls, result.consistent
    base = [{"name": name, "combination": comb, "ols": float(ols.x[k]), "ols_std": float(ols.std[k]),
             "wls": float(wls.x[k]), "wls_std": float(wls.std[k]), "consistent": float(cons.x[k])}
            for k, (name, comb) in enumerate(zip(layout.names, layout.combinations))]
    robot = result.robot
    doc = {
        "robot": robot.name,
        "samples": result.samples,
        "condition_number": ols.condition,
        "condition_number_scaled_columns": ols.condition_scaled,
        "noise_std_per_joint": [float(s) for s in ols.sigma],
        "parameters": base,
        "ols_physical": result.ols_physical(),
        "solver": cons.solver,
        "links": result.standard_table(),
        "physical_parameters": result.parameters,
        "theta_hat0": {"names": list(robot.theta_names), "values": [float(v) for v in result.theta_hat0]},
    }
    if validation is not None:
        doc["validation"] = validation
    return doc


def validation_figure(result: Identification, meas: Measurements, path: Path) -> None:
    """Measured and predicted (consistent estimate) torque per joint over time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    predicted = result.predict(meas)
    n = result.robot.n
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n + 0.8), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(meas.t, meas.tau[:, i], lw=1.0, label="measured")
        ax.plot(meas.t, predicted[:, i], lw=1.0, ls="--", label="predicted (consistent)")
        unit = "N" if result.robot.joint_types[i] == "prismatic" else "N m"
        ax.set_ylabel(f"tau{i + 1} ({unit})")
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t (s)")              # as every figure of rrarm-sim
    fig.suptitle(f"{result.robot.name}: validation torque, measured vs predicted")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def adaptive_scenario(result: Identification, description: str) -> str:
    """A Slotine-Li scenario on the identified robot (the description beside it, which needs
    rrarm-derive first), theta_hat(0) the identified theta followed by the identified friction.  Gains scaled to the arm: K_D_i = 20
    H_ii(0) and Gamma_k = 0.1 s_k^2 (s the link's mass, mass x length or mass x length^2 of the
    estimate, rrarm.identify.consistent.scales) -- a starting point, not a tuning."""
    robot = result.identified
    n = robot.n
    H = robot.H(np.zeros(n))
    K_D = [float(20.0 * H[i, i]) for i in range(n)]
    s = scales(robot, of_parameters(robot, robot.parameters))
    gamma = [float(0.1 * v ** 2) for v in s]
    if len(gamma) != len(robot.theta_names):       # the paper's theta (rr): one scale for all
        gamma = [0.1] * len(robot.theta_names)
    gamma += [0.1] * (len(robot.theta_friction_names) - len(robot.theta_names))   # d1..dn (Fc, offset)
    name = f"{result.robot.name}_identified_adaptive"
    doc = {
        "name": name,
        "description": f"Slotine-Li adaptive tracking on the identified {result.robot.name}, "
                       "theta_hat(0) the identified theta",
        "robot": f"./{description}",
        "plant": {"type": "arm"},
        "reference": {"type": "sinusoid", "amplitude": [0.3] * n, "omega": [1.0 + 0.25 * i for i in range(n)]},
        "controller": {"type": "adaptive", "friction": True, "K_D": K_D, "lam": 5.0, "Gamma": gamma,
                       "theta_hat0": [float(v) for v in result.theta_hat0]
                       + [float(result.parameters[k]) for k in robot.theta_friction_names[len(robot.theta_names):]]},
        "simulation": {"t_final": 10.0, "dt": 0.001},
    }
    header = (f"# Written by rrarm-identify.  The plant is the identified arm itself; to run the law on\n"
              f"# the real one, give plant.params.  First: rrarm-derive {description}"
              + (" --tip " + _tip(result) if description.endswith(".urdf") else "") + "\n")
    return header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120)


def _tip(result) -> str:
    from rrarm.identify.urdf import tip_of
    return tip_of(result.robot) or "LINK"


def write_json(path: Path, doc: dict) -> None:
    path.write_text(json.dumps(doc, indent=1) + "\n")
