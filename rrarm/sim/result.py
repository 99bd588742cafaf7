"""SimResult: the data of one run (python-control's TimeResponseData in spirit)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


# metrics() and plot() are computed by the analysis layer above this one, which registers its
# functions here when it is imported (any public name of rrarm imports it): the simulation layer never
# imports upward (docs/design.md §1).
_ANALYSIS: dict = {}


def register_analysis(**functions) -> None:
    """analysis.metrics(result, **kw) -> dict and analysis.figures(result) -> {name: Figure}."""
    _ANALYSIS.update(functions)


def _analysis(name: str):
    if name not in _ANALYSIS:
        raise RuntimeError(f"SimResult.{name}: import rrarm.analysis first (using any public name of rrarm does)")
    return _ANALYSIS[name]


@dataclass
class SimResult:
    name: str
    t: np.ndarray            # (N,) sample times
    q: np.ndarray            # (N, n) joint positions (n = the plant's joints)
    qd: np.ndarray           # (N, n) joint velocities
    tau: np.ndarray          # (N, n) applied torque (after saturation)
    xc: np.ndarray           # (N, n_c) controller states
    xc_names: list
    desired: dict            # q_d, qd_d, qdd_d: (N, n) each
    p: np.ndarray            # (N, n_p) plant's true parameters at each sample
    events: tuple = ()
    meta: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)   # extra logged signals (x, xd, f_e, det_J, ...): (N,) or (N, k)

    @classmethod
    def from_states(cls, loop, Z: np.ndarray, S: np.ndarray, name: str, events=()) -> "SimResult":
        """Z: (N, nz) stored z = (x, n, p, ...) per sample (a sampled-data loop keeps its sensor
        buffer after p); S: (N, n_sig) the loop's logged signals (loop.signal_layout gives their
        names and sizes); the result keeps views of both."""
        nx, np_, n = loop.nx, loop.plant.n_states, loop.plant.n
        named, k = {}, 0
        for key, size in loop.signal_layout:
            # Scalar signals (f_d, det_J, ...) as (N,), the others (N, size).
            named[key] = S[:, k] if size == 1 and key != "tau" else S[:, k:k + size]
            k += size
        extra = {k: named.pop(k) for k in getattr(loop, "extra_signal_names", ())}
        meta = {"dt": loop.dt, "plant": loop.plant.kind, "controller": type(loop.controller).__name__, "n": n}
        if getattr(loop.plant, "joint_types", None) is not None:      # a plant that is no robot says it itself
            meta["joint_types"] = tuple(loop.plant.joint_types)
        if hasattr(loop.plant, "parameter_names"):       # what the columns of p are (m, k_e of a mass on a spring)
            meta["parameter_names"] = list(loop.plant.parameter_names())
        robot = getattr(loop.plant, "robot", None)
        if robot is not None:
            # The truth's robot (folder as text): the analysis layer's true theta and base parameters.
            meta.update(robot=robot.name, robot_folder=str(robot.folder))
        # q, qd from the plant's declared layout (JointStates: q1..qn, qd1..qdn).  Every array but
        # t is a view of Z or S (no copy: rrarm.sim.simulate computes them for this result alone).
        q, qd = loop.plant.outputs(Z[:, :np_].T)
        return cls(name=name, t=Z[:, nx] * loop.dt, q=np.asarray(q).T, qd=np.asarray(qd).T, tau=named.pop("tau"),
                   xc=Z[:, np_:nx], xc_names=list(loop.controller.state_names()), desired=named,
                   p=Z[:, nx + 1:nx + 1 + loop.n_p], events=tuple(events), meta=meta, signals=extra)

    @property
    def e(self) -> np.ndarray:
        """(N, n) tracking error q - q_d."""
        return self.q - self.desired["q_d"]

    @property
    def edot(self) -> np.ndarray:
        return self.qd - self.desired["qd_d"]

    def metrics(self, **kwargs) -> dict:
        """The numbers of metrics.json (rrarm.analysis.metrics.metrics); reference switch times are taken
        from the run when it had a pulse reference."""
        return _analysis("metrics")(self, **kwargs)

    def plot(self) -> dict:
        """The figures that apply to this run, {file name: matplotlib Figure}."""
        return _analysis("figures")(self)

    # -- task space and force (operational-space and force controllers) ----------------------
    @property
    def x_e(self) -> np.ndarray | None:
        """(N, 2) task-space error x - x_d of the end effector, None when the run has no x_d."""
        if "x_d" not in self.desired or "x" not in self.signals:
            return None
        return self.signals["x"] - self.desired["x_d"]

    @property
    def force_error(self) -> np.ndarray | None:
        """(N,) contact force error f_e - f_d, None when the run has no force signals."""
        if "f_d" not in self.desired or "f_e" not in self.signals:
            return None
        return self.signals["f_e"] - self.desired["f_d"]

    def state(self, name: str) -> np.ndarray:
        return self.xc[:, self.xc_names.index(name)]

    def to_pandas(self):
        """The named columns of timeseries.csv as a DataFrame."""
        import pandas as pd
        return pd.DataFrame(self.columns())

    def columns(self) -> dict:
        """{name: (N,) array}: t, q1..qn qd1..qdn q_d1..q_dn qd_d1..qd_dn e1..en edot1..edotn
        tau1..taun, the controller states (theta_hat1.., ...), then task-space and force signals if any."""
        cols = {"t": self.t}
        n = self.q.shape[1]
        for key, value in (("q", self.q), ("qd", self.qd), ("q_d", self.desired["q_d"]),
                           ("qd_d", self.desired["qd_d"]), ("e", self.e), ("edot", self.edot), ("tau", self.tau)):
            for i in range(n):
                cols[f"{key}{i + 1}"] = value[:, i]
        for j, n in enumerate(self.xc_names):
            cols[n] = self.xc[:, j]
        # Task-space and force signals when the run has them (x_d1 x_d2 f_d, x1 x2 f_e det_J ...).
        for key, value in [*((k, v) for k, v in self.desired.items() if k not in ("q_d", "qd_d", "qdd_d")),
                           *self.signals.items()]:
            if value.ndim == 1:
                cols[key] = value
            else:
                for i in range(value.shape[1]):
                    cols[f"{key}{i + 1}"] = value[:, i]
        return cols
