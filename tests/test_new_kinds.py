"""A new kind is one module: a throwaway plant, two references, a controller and its certificate are
registered here -- one entry each, no other file touched -- and run end to end: a scenario file
names them, rrarm.simulate and rrarm-sim run it, rrarm-verify certifies it (docs/design.md §5
shows the same example).

    plant       point_masses:  m qdd_i + c qd_i = tau_i per joint, inputs q0, qd0 (z0) and m, c (p)
    reference   cosine:        q_d = A (1 - cos w t), bounded by (2 |A|, |A| w, |A| w^2)
                chirp:         q_d = A sin(w0 t + k t^2 / 2): qd_d grows with t, declares no bound
    controller  pd_feedforward: tau = m qdd_d + c qd_d - K_P e - K_D edot (the belief m, c)
    certificate pd_feedforward_exact: with the belief exact, m edd + (K_D + c) edot + K_P e = 0, so
                V = 1/2 (m edot^T edot + e^T K_P e), Vdot = -edot^T (K_D + c) edot: K_P > 0, K_D > 0,
                the belief equal to the plant, the trajectory bounded; no lemma of a robot

The run is checked against the closed form of that error equation (not against rrarm's numbers),
its numbers share one loop, and verify refuses the chirp, a wrong belief and a negative gain.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import ClassVar, Literal

import casadi as ca
import numpy as np
import pytest
from pydantic import Field, ValidationInfo, field_validator

import rrarm
from rrarm.control.base import Stateless, as_ca, gain_matrix, no_states, trajectory_desired
from rrarm.control.registry import Certificate, ControllerEntry, register_controller, unregister_controller
from rrarm.model.spec_robot import default_robot, robot_of, vector
from rrarm.model.spec_types import Gain, Number, Spec, Vector
from rrarm.sim import loop_cache
from rrarm.sim.plants import JointStates
from rrarm.sim.registry import Bound, Inputs, PlantEntry, ReferenceEntry, register_plant, register_reference
from rrarm.sim.registry import PLANTS, REFERENCES
from rrarm.stability.certificate_registry import CertificateEntry, register_certificate, unregister_certificate


# -- the plant ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PointMasses(JointStates):
    """n decoupled masses with viscous friction: m qdd + c qd = tau per joint; p = (m, c)."""

    m: float = 1.0
    c: float = 0.0
    q0: tuple = (0.0, 0.0)
    qd0: tuple = (0.0, 0.0)
    n: int = 2
    kind = "point_masses"

    def parameter_vector(self):
        return np.array([self.m, self.c])

    def dynamics(self, x, tau, p):
        qd = x[self.n:]
        return ca.vertcat(qd, (tau - p[1] * qd) / p[0])


class PointMassesSpec(Spec):
    type: Literal["point_masses"]
    m: Number = Field(gt=0)
    c: Number = Field(0.0, ge=0)
    q0: Vector
    qd0: Vector

    @field_validator("q0", "qd0")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector(info.field_name, v, robot.n, robot)

    @property
    def kind(self) -> str:
        return "point_masses"

    def build(self, robot=None):
        n = (robot or default_robot()).n
        return PointMasses(self.m, self.c, tuple(self.q0), tuple(self.qd0), n)


# -- the references -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cosine:
    """q_d = A (1 - cos w t) per joint."""

    amplitude: tuple
    omega: tuple
    parametric = True

    def signals(self, t):
        A, w = as_ca(self.amplitude), as_ca(self.omega)
        return {"q_d": A * (1 - ca.cos(w * t)), "qd_d": A * w * ca.sin(w * t), "qdd_d": A * w**2 * ca.cos(w * t)}


@dataclass(frozen=True)
class Chirp:
    """q_d = A sin(w0 t + k t^2 / 2): its rate grows without bound."""

    amplitude: tuple
    omega: tuple
    rate: float = 1.0
    parametric = True

    def signals(self, t):
        A, w = as_ca(self.amplitude), as_ca(self.omega)
        phase, freq = w * t + self.rate * t**2 / 2, w + self.rate * t
        return {"q_d": A * ca.sin(phase), "qd_d": A * freq * ca.cos(phase),
                "qdd_d": A * (self.rate * ca.cos(phase) - freq**2 * ca.sin(phase))}


class _PerJoint(Spec):
    amplitude: Vector
    omega: Vector

    @field_validator("amplitude", "omega")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector(info.field_name, v, robot.n, robot)


class CosineSpec(_PerJoint):
    type: Literal["cosine"]

    def build(self):
        return Cosine(tuple(self.amplitude), tuple(self.omega))


class ChirpSpec(_PerJoint):
    type: Literal["chirp"]
    rate: Number = 1.0

    def build(self):
        return Chirp(tuple(self.amplitude), tuple(self.omega), self.rate)


# -- the controller --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PDFeedForward(Stateless):
    """tau = m qdd_d + c qd_d - K_P e - K_D edot, with the belief m, c of the plant."""

    K_P: np.ndarray
    K_D: np.ndarray
    m: float
    c: float
    name: ClassVar[str] = "pd_feedforward"
    parametric: ClassVar[bool] = True

    def law(self, t, q, qd, xc, ref):
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        tau = self.m * ref["qdd_d"] + self.c * ref["qd_d"] - ca.mtimes(as_ca(self.K_P), e) - ca.mtimes(as_ca(self.K_D), edot)
        return tau, no_states()

    desired = staticmethod(trajectory_desired)


def pd_feedforward_numpy(c, t, q, qd, xc, sig):
    # tau = m qdd_d + c qd_d - K_P (q - q_d) - K_D (qd - qd_d)
    return (c.m * sig["qdd_d"] + c.c * sig["qd_d"] - np.asarray(c.K_P) @ (q - sig["q_d"])
            - np.asarray(c.K_D) @ (qd - sig["qd_d"])), np.zeros(0)


class PDFeedForwardSpec(Spec):
    type: Literal["pd_feedforward"]
    K_P: Gain
    K_D: Gain
    m: Number = Field(description="the believed mass")
    c: Number = Field(0.0, description="the believed friction")

    def build(self, plant, robot=None):
        n = (robot or default_robot()).n
        return PDFeedForward(gain_matrix(self.K_P, n, "K_P"), gain_matrix(self.K_D, n, "K_D"), self.m, self.c)


RECORD = {
    "title": "PD with feed-forward of the believed mass and friction",
    "V": "1/2 (m edot^T edot + e^T K_P e)", "Vdot": "-edot^T (K_D + c) edot", "holds": True, "residual": "0",
    "accepted": True, "holds_when": [],
    "conditions": [
        {"gain": "K_P", "requirement": "symmetric positive definite", "why": "V > 0"},
        {"gain": "K_D", "requirement": "positive definite", "why": "Vdot < 0 for edot != 0"},
        {"model": "m, c", "parameters": ["m", "c"], "requirement": "equal", "why": "the feed-forward cancels m qdd_d + c qd_d"},
        {"trajectory": "q_d, qd_d, qdd_d", "requirement": "bounded", "why": "bounded torque"}]}

ENTRIES = [
    PlantEntry("point_masses", PointMasses, PointMassesSpec, space="joint", robot=False,
               inputs=Inputs(z0=("q0", "qd0"), p=("m", "c")),
               example=lambda n: {"m": 2.0, "c": 0.5, "q0": [0.1] * n, "qd0": [0.0] * n}),
    ReferenceEntry("cosine", Cosine, CosineSpec, space="joint", signals=("q_d", "qd_d", "qdd_d"),
                   bounded=Bound("(2 * abs(amplitude), abs(amplitude * omega), abs(amplitude) * omega**2)"),
                   example=lambda n, plant: {"amplitude": [0.3] * n, "omega": [2.0] * n}),
    ReferenceEntry("chirp", Chirp, ChirpSpec, space="joint", signals=("q_d", "qd_d", "qdd_d"), bounded=None,
                   example=lambda n, plant: {"amplitude": [0.3] * n, "omega": [2.0] * n}),
    ControllerEntry("pd_feedforward", PDFeedForward, PDFeedForwardSpec, space="joint",
                    consumes=("q_d", "qd_d", "qdd_d"), plant_spaces=("joint",), needs_robot=False,
                    certificate=Certificate("pd_feedforward_exact"), certified_law=pd_feedforward_numpy,
                    exportable=True, examples=lambda n, plant: [{"K_P": 40.0, "K_D": 9.0, "m": 2.0, "c": 0.5}]),
    CertificateEntry("pd_feedforward_exact", lemmas=(), record=RECORD),
]


@pytest.fixture
def new_kinds():
    registers = {PlantEntry: register_plant, ReferenceEntry: register_reference, ControllerEntry: register_controller,
                 CertificateEntry: register_certificate}
    for e in ENTRIES:
        registers[type(e)](e)
    try:
        yield
    finally:
        unregister_controller("pd_feedforward")
        unregister_certificate("pd_feedforward_exact")
        PLANTS.unregister("point_masses")
        REFERENCES.unregister("cosine")
        REFERENCES.unregister("chirp")


SCENARIO = """name: new_kinds
robot: rr
plant: {type: point_masses, m: 2.0, c: 0.5, q0: [0.2, -0.1], qd0: [0.0, 0.3]}
reference: {type: cosine, amplitude: [0.3, -0.2], omega: [2.0, 3.0]}
controller: {type: pd_feedforward, K_P: 40.0, K_D: 9.0, m: 2.0, c: 0.5}
simulation: {t_final: 2.0, dt: 0.001}
"""


def closed_form(t, e0, ed0, m, K_D, K_P):
    """e(t) of m e'' + K_D e' + K_P e = 0 (underdamped), e(0) = e0, e'(0) = ed0."""
    a, w = K_D / (2 * m), np.sqrt(K_P / m - (K_D / (2 * m)) ** 2)
    return np.exp(-a * t)[:, None] * (e0 * np.cos(w * t)[:, None] + (ed0 + a * e0) / w * np.sin(w * t)[:, None])


def test_new_kinds_run_end_to_end(new_kinds, tmp_path, capsys):
    from rrarm.cli.sim import main as sim_main
    from rrarm.cli.verify import main as verify_main
    from rrarm.stability.verify import verify_scenario
    path = tmp_path / "new_kinds.yaml"
    path.write_text(SCENARIO)
    s = rrarm.load_scenario(path)
    result = rrarm.simulate(s)
    # m e'' + (K_D + c) e' + K_P e = 0 with e(0) = q0 - q_d(0) = q0, e'(0) = qd0 - qd_d(0) = qd0
    expected = closed_form(result.t, np.array([0.2, -0.1]), np.array([0.0, 0.3]), 2.0, 9.0 + 0.5, 40.0)
    np.testing.assert_allclose(result.e, expected, atol=1e-9)
    assert np.abs(result.e[0]).max() > 0.09                # a transient, not a run that sits still
    (check,) = verify_scenario(s)
    assert check.ok and check.certificate == "pd_feedforward_exact", check.failures
    bounded = next(c for c in check.conditions if c.requirement == "bounded")
    assert bounded.value == "cosine: |q_d| <= (0.6, 0.4), |qd_d| <= (0.6, 0.6), |qdd_d| <= (1.2, 1.8)"
    assert verify_main([str(path)]) == 0
    out = tmp_path / "run"
    assert sim_main([str(path), "--out", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "new_kinds" and (out / "timeseries.csv").is_file()
    capsys.readouterr()


def test_new_kinds_share_one_loop_per_structure(new_kinds, tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text(SCENARIO)
    first = rrarm.simulate(rrarm.load_scenario(path))
    loops = loop_cache.build_count()
    path.write_text(SCENARIO.replace("K_P: 40.0", "K_P: 60.0").replace("m: 2.0, c: 0.5, q0", "m: 2.5, c: 0.7, q0")
                    .replace("omega: [2.0, 3.0]", "omega: [1.0, 1.5]"))
    second = rrarm.simulate(rrarm.load_scenario(path))
    assert loop_cache.build_count() == loops and not np.allclose(first.q, second.q)


@pytest.mark.parametrize("edit, failure", [
    (lambda s: s.replace("type: cosine", "type: chirp"),
     "q_d, qd_d, qdd_d bounded: not met (the chirp reference declares no bound on its signals: not certified)"),
    (lambda s: s.replace("K_D: 9.0, m: 2.0", "K_D: 9.0, m: 2.2"), "m, c equal: not met (differ: m 2.2 vs plant 2)"),
    (lambda s: s.replace("K_D: 9.0", "K_D: -9.0"), "K_D positive definite: not met (min eig -9)"),
], ids=["chirp", "belief", "negative-K_D"])
def test_verify_refuses_what_the_entries_do_not_support(new_kinds, tmp_path, edit, failure):
    from rrarm.stability.verify import verify_scenario
    path = tmp_path / "bad.yaml"
    path.write_text(edit(SCENARIO))
    (check,) = verify_scenario(rrarm.load_scenario(path))
    assert failure in check.failures, check.failures


def test_the_new_kinds_are_gone_when_unregistered():
    from rrarm.scenario.schema import ScenarioError, parse_scenario
    import yaml
    with pytest.raises(ScenarioError, match="plant: Input tag 'point_masses' found using 'type' does not match"):
        parse_scenario(yaml.safe_load(SCENARIO))
