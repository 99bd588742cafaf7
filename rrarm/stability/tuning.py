"""PID tuning for a crossover frequency and a phase margin (docs/tuning.md).

The controller is one PID of eq. 27 per joint (Simulink's parallel form, filtered derivative),
here written on the error r - y, the textbook sign (rrarm's scenarios measure the error the
other way, q - q_d, so their gains are these negated: `Tuning.scenario_gains`):

    C(s) = Kp + Ki/s + Kd N s/(s + N),   L(s) = C(s) G(s)                                (eq. 27)

Two conditions fix two unknowns at the target crossover w_c and phase margin PM:

    |L(j w_c)| = 1,   arg L(j w_c) = -180 deg + PM.

The third is fixed by choice: Ti = ti_td * Td with Ki = Kp/Ti, Kd = Kp Td (default ti_td = 4, the
classical ratio of Ziegler-Nichols and of the "double zero" PID: C's two zeros coincide at
s = -1/(2 Td) for an unfiltered derivative, so the PID adds no resonance of its own), and N is
the user's filter coefficient.  Then C = Kp F(Td) with

    F(j w) = 1 + 1/(j w Ti) + j w Td N/(j w + N),

whose phase rises strictly with Td from -90 deg (Td -> 0, integral action) to 90 - atan(w/N) deg
(Td -> oo, filtered derivative): the phase condition arg F(j w_c) = -180 + PM - arg G(j w_c) has
one root, found by scipy.optimize.brentq on log Td, and the magnitude condition gives
Kp = 1 / |F(j w_c) G(j w_c)|.  A target whose phase lies outside that interval (or on its edges,
where Td would be 0 or infinite) is unreachable by any PID of this form and refused.

The tuned loop is then measured with python-control (stability_margins over every crossover,
closed-loop poles from feedback); the target is refused as well when the loop crosses |L| = 1
more than once, misses the requested numbers or is unstable in closed loop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.optimize import brentq

from rrarm.control.pid import TABLE_II, PIDBlock
from rrarm.stability.plant_models import ArmLinearisation, JointPlant

__all__ = ["Loop", "JointTuning", "Target", "Tuning", "TuningError", "loop", "table_ii_loop", "tune",
           "tune_joint"]

# The measured loop must meet the target to this (the solve is exact up to brentq's xtol).
_RTOL_WC, _ATOL_PM = 1e-6, 1e-6
_GM_AT_POLE = 1e-9


class TuningError(ValueError):
    """A target that cannot be tuned; `option` names the command-line option it comes from."""

    def __init__(self, option: str, message: str):
        super().__init__(f"--{option}: {message}")
        self.option = option


def _finite(option: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TuningError(option, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise TuningError(option, f"must be finite, got {value}")
    return float(value)


# The ranges of the target's numbers (docs/tuning.md §3): beyond them the loop's polynomials
# (products such as Kd N, Kp / Ti) leave what double precision represents, or the design is no
# longer a PID (Ti/Td of 1e6: no integral action left to speak of).
BANDWIDTH_MAX = 1e6            # rad/s
N_MAX = 1e9                    # 1/s
TI_TD_RANGE = (1e-3, 1e3)
# The largest coefficient of a joint model 1/(m s^2 + d s + k): far outside, the loop's
# polynomials under- or overflow (b = 1e-100 in eq. 25 already does).
PLANT_SCALE = (1e-30, 1e30)


@dataclass(frozen=True)
class Target:
    """bandwidth: crossover w_c [rad/s] in (0, BANDWIDTH_MAX]; phase_margin [deg] in (0, 90);
    N in (0, N_MAX]; ti_td = Ti/Td in TI_TD_RANGE."""

    bandwidth: float
    phase_margin: float
    N: float = 100.0
    ti_td: float = 4.0

    def __post_init__(self):
        for option, name in (("bandwidth", "bandwidth"), ("phase-margin", "phase_margin"), ("N", "N"),
                             ("ti-td", "ti_td")):
            value = _finite(option, getattr(self, name))
            if name == "phase_margin":
                if not 0.0 < value < 90.0:
                    raise TuningError(option, f"must be between 0 and 90 degrees (exclusive), got {value:g}")
            elif value <= 0.0:
                raise TuningError(option, f"must be positive, got {value:g}")
            top = {"bandwidth": BANDWIDTH_MAX, "N": N_MAX, "ti_td": TI_TD_RANGE[1]}.get(name)
            if name == "ti_td" and value < TI_TD_RANGE[0]:
                raise TuningError(option, f"must be at least {TI_TD_RANGE[0]:g}, got {value:g}")
            if top is not None and value > top:
                raise TuningError(option, f"must be at most {top:g}, got {value:g}")
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class Loop:
    """The measured open loop L = C G: every gain crossover wgc [rad/s] with its phase margin pm
    [deg], the smallest gain margin gm (a ratio; inf when the phase never crosses -180 deg) at wpc,
    and the closed-loop poles of L / (1 + L)."""

    wgc: tuple[float, ...]
    pm: tuple[float, ...]
    gm: float
    wpc: float
    poles: np.ndarray = field(repr=False)

    @property
    def stable(self) -> bool:
        return bool(np.all(self.poles.real < 0.0))

    @property
    def gm_db(self) -> float:
        return 20.0 * math.log10(self.gm) if math.isfinite(self.gm) and self.gm > 0 else math.inf

    def as_dict(self) -> dict:
        return {"crossover_rad_s": list(self.wgc), "phase_margin_deg": list(self.pm),
                "gain_margin": _json_number(self.gm), "gain_margin_db": _json_number(self.gm_db),
                "phase_crossover_rad_s": _json_number(self.wpc), "stable": self.stable,
                "poles": [[float(p.real), float(p.imag)] for p in self.poles]}


def _json_number(x: float):
    return float(x) if math.isfinite(x) else None       # JSON has no inf / nan


def loop(L: control.TransferFunction) -> Loop:
    """The margins of L (control.stability_margins, all crossovers) and the poles of feedback(L, 1)."""
    gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(L, returnall=True)
    gm, wpc = np.atleast_1d(gm), np.atleast_1d(wpc)
    # A phase crossover at an undamped plant pole (d = 0, k > 0: L is infinite there and its phase
    # jumps by 180 deg) comes back as gm ~ 1e-15; no gain change moves a closed-loop pole through
    # it, so it is not a margin.
    keep = gm > _GM_AT_POLE
    gm, wpc = gm[keep], wpc[keep]
    k = int(np.argmin(gm)) if gm.size else None
    order = np.argsort(np.atleast_1d(wgc))
    return Loop(wgc=tuple(float(w) for w in np.atleast_1d(wgc)[order]),
                pm=tuple(float(p) for p in np.atleast_1d(pm)[order]),
                gm=float(gm[k]) if k is not None else math.inf,
                wpc=float(wpc[k]) if k is not None else math.nan,
                poles=np.sort_complex(control.feedback(L, 1).poles()))


def tune_joint(plant: JointPlant, target: Target, joint: int = 1) -> tuple[PIDBlock, float]:
    """(C, Td): the PID of eq. 27 on r - y (positive gains) meeting the target on `plant`."""
    w, N, ratio = target.bandwidth, target.N, target.ti_td
    G = complex(plant.response(w))
    need = -180.0 + target.phase_margin - math.degrees(np.angle(G))      # arg F(j w_c) [deg]
    need = (need + 180.0) % 360.0 - 180.0                                # in (-180, 180]
    top = 90.0 - math.degrees(math.atan(w / N))

    def F(Td: float) -> complex:
        return 1.0 + 1.0 / (1j * w * ratio * Td) + 1j * w * Td * N / (1j * w + N)

    def phase_gap(log_Td: float) -> float:
        return math.degrees(np.angle(F(math.exp(log_Td)))) - need

    lo, hi = math.log(1e-9 / w), math.log(1e9 / w)       # Td from 1e-9 to 1e9 periods / (2 pi)
    if not (phase_gap(lo) < 0.0 < phase_gap(hi)):
        hint = ("a higher --bandwidth or a larger --phase-margin" if need < 0 else
                "a lower --bandwidth, a smaller --phase-margin or a larger --N")
        raise TuningError("phase-margin", f"{target.phase_margin:g} deg at --bandwidth {w:g} rad/s is unreachable "
                          f"for joint {joint} (plant {plant.text()}, phase {math.degrees(np.angle(G)):.1f} deg "
                          f"there): the PID would have to add {need:.1f} deg, and with N = {N:g} it adds "
                          f"between -90 and {top:.1f} deg; try {hint}")
    Td = math.exp(brentq(phase_gap, lo, hi, xtol=1e-14, rtol=1e-14))
    Kp = 1.0 / abs(F(Td) * G)
    return PIDBlock(Kp=Kp, Ki=Kp / (ratio * Td), Kd=Kp * Td, N=N), Td


def table_ii_loop(plant: JointPlant, joint: int) -> Loop:
    """The loop of the paper's two PID blocks of joint 1 or 2 (Table II) on `plant`.

    Table II's blocks act on e = q - q_d and on edot = s e: tau = C_q(s) e + C_qd(s) s e.  On the
    error r - y = -e that is the controller C_eq(s) = -(C_q(s) + s C_qd(s)), L = C_eq G: the minus
    turns the printed negative gains into the positive ones of a textbook loop.  (C_eq is not one
    eq. 27 block: s C_qd = Kp_qd s + Ki_qd adds a pure derivative -Kp_qd and a proportional
    gain -Ki_qd, because the velocity is measured.)
    """
    q, qd = TABLE_II[f"q{joint}"], TABLE_II[f"qd{joint}"]
    s_C_qd = control.tf([qd.Kp, qd.Ki], [1.0])               # s (Kp + Ki/s)
    if qd.Kd:
        s_C_qd = s_C_qd + control.tf([qd.Kd * qd.N, 0.0, 0.0], [1.0, qd.N])
    return loop(-(q.tf() + s_C_qd) * plant.tf())


@dataclass(frozen=True)
class JointTuning:
    """One joint: its plant, the tuned PID (on r - y), Ti and Td, the measured loop, and Table II's
    loop on the same plant (joints 1 and 2 only)."""

    joint: int
    plant: JointPlant
    pid: PIDBlock
    Ti: float
    Td: float
    loop: Loop
    table_ii: Loop | None

    def as_dict(self) -> dict:
        return {"joint": self.joint, "plant": {"m": self.plant.m, "d": self.plant.d, "k": self.plant.k,
                                               "tf": self.plant.text()},
                "pid": vars(self.pid).copy(), "Ti": self.Ti, "Td": self.Td, "loop": self.loop.as_dict(),
                "table_ii": None if self.table_ii is None else {
                    "blocks": {b: vars(TABLE_II[f"{b}{self.joint}"]).copy() for b in ("q", "qd")},
                    "loop": self.table_ii.as_dict()}}


@dataclass(frozen=True)
class Tuning:
    """Every joint's tuning; `coupled_poles`: the closed loop of all the PIDs on the coupled
    linearised arm (None for the decoupled linear plant)."""

    plant: str
    target: Target
    joints: tuple[JointTuning, ...]
    coupled_poles: np.ndarray | None = field(default=None, repr=False)

    @property
    def coupled_stable(self) -> bool | None:
        return None if self.coupled_poles is None else bool(np.all(self.coupled_poles.real < 0.0))

    def scenario_gains(self) -> dict:
        """The PID blocks of a scenario (rrarm.control.pid): q<i> gets the tuned PID negated (the
        scenario's error is q - q_d), qd<i> is switched off (all gains zero)."""
        n = len(self.joints)
        gains = {}
        for j in self.joints:
            gains[f"q{j.joint}"] = {"Kp": -j.pid.Kp, "Ki": -j.pid.Ki, "Kd": -j.pid.Kd, "N": j.pid.N}
        for j in self.joints:
            gains[f"qd{j.joint}"] = {"Kp": 0.0, "Ki": 0.0, "Kd": 0.0, "N": j.pid.N}
        assert len(gains) == 2 * n
        return gains

    def as_dict(self) -> dict:
        return {"plant": self.plant, "target": vars(self.target).copy(),
                "sign_convention": "pid: C(s) on r - y (positive gains); scenario_gains: on q - q_d "
                                   "(negated), as Table II",
                "joints": [j.as_dict() for j in self.joints], "scenario_gains": self.scenario_gains(),
                "coupled": None if self.coupled_poles is None else {
                    "stable": self.coupled_stable,
                    "poles": [[float(p.real), float(p.imag)] for p in self.coupled_poles]}}


def _check(measured: Loop, target: Target, joint: int, plant: JointPlant) -> None:
    """Refuse a loop that does not do what was asked (another crossover, an unstable closed loop)."""
    w = target.bandwidth
    where = f"{target.phase_margin:g} deg at --bandwidth {w:g} rad/s is unreachable for joint {joint}"
    others = [x for x in measured.wgc if abs(x - w) > _RTOL_WC * w]
    if others:
        hint = ""
        if plant.unstable_poles.size:
            hint = (f" (the plant has an unstable pole at {max(plant.unstable_poles.real):.4g} rad/s: "
                    f"a crossover well above it is needed)")
        raise TuningError("phase-margin", f"{where}: the tuned loop also crosses |L| = 1 at "
                          f"{', '.join(f'{x:.4g}' for x in others)} rad/s{hint}")
    if not measured.wgc or abs(measured.pm[0] - target.phase_margin) > _ATOL_PM:
        raise TuningError("phase-margin", f"{where}: the tuned loop has phase margin "
                          f"{measured.pm[0] if measured.pm else math.nan:.4g} deg")
    if not measured.stable:
        worst = max(measured.poles, key=lambda p: p.real)
        raise TuningError("phase-margin", f"{where}: the closed loop is unstable (pole {worst:.4g})")


def _coupled_poles(lin: ArmLinearisation, pids) -> np.ndarray:
    """Poles of the coupled linearised arm under the n decentralised PIDs (u_i = C_i (r_i - y_i))."""
    C = control.append(*(control.tf2ss(p.tf()) for p in pids))
    L = control.series(C, lin.ss())
    return np.sort_complex(control.feedback(L, np.eye(lin.n)).poles())


def _representable(plant: JointPlant, option: str, joint: int) -> None:
    """TuningError(option) for a plant whose numbers are not finite or whose gain at every
    frequency is beyond double precision (b = 1e-300 in eq. 25: 1/(1e300 s^2 + ...))."""
    coefficients = (plant.m, plant.d, plant.k)
    if not all(math.isfinite(c) for c in coefficients) or not plant.m > 0:
        raise TuningError(option, f"joint {joint}: the plant {plant.text()} is not a finite model with a positive "
                          "inertia")
    scale = max(abs(c) for c in coefficients)
    if not PLANT_SCALE[0] <= scale <= PLANT_SCALE[1]:
        raise TuningError(option, f"joint {joint}: the plant {plant.text()} has coefficients of magnitude "
                          f"{scale:.3g}: the gains it needs are beyond double precision")


def _measured(pid: PIDBlock, Td: float, plant: JointPlant, option: str, joint: int) -> Loop:
    """The loop of a tuned joint; TuningError(option) when the gains or the loop are not finite."""
    gains = (pid.Kp, pid.Ki, pid.Kd, Td)
    why = None
    if all(math.isfinite(g) and g > 0 for g in gains):
        try:
            measured = loop(pid.tf() * plant.tf())
            if np.all(np.isfinite(measured.poles)):
                return measured
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    raise TuningError(option, f"joint {joint}: the plant {plant.text()} needs gains (Kp {pid.Kp:.3g}, Ki "
                      f"{pid.Ki:.3g}, Kd {pid.Kd:.3g}) whose loop cannot be evaluated in double precision"
                      + (f" ({why})" if why else ""))


def tune(plants, target: Target, description: str = "", linearisation: ArmLinearisation | None = None,
         option: str = "plant") -> Tuning:
    """Tune one PID per joint plant; Table II is compared on joints 1 and 2 when there are two.
    `option` names where the plants come from (TuningError when they cannot be tuned)."""
    plants = tuple(plants)
    joints = []
    for i, plant in enumerate(plants, start=1):
        _representable(plant, option, i)
        pid, Td = tune_joint(plant, target, i)
        measured = _measured(pid, Td, plant, option, i)
        _check(measured, target, i, plant)
        joints.append(JointTuning(joint=i, plant=plant, pid=pid, Ti=target.ti_td * Td, Td=Td, loop=measured,
                                  table_ii=table_ii_loop(plant, i) if len(plants) == 2 else None))
    poles = None if linearisation is None else _coupled_poles(linearisation, [j.pid for j in joints])
    return Tuning(plant=description, target=target, joints=tuple(joints), coupled_poles=poles)
