"""What a sampled-data run adds to the loop (docs/sampled.md): the control rate, the sensor path
(a delay of whole periods, seeded noise, encoder quantisation) and the actuator's saturation.

    Sampling(rate=500.0, delay_samples=1, noise_q=1e-4, noise_qd=1e-3, resolution=2 * pi / 4096,
             saturation=(50.0, 20.0), seed=7)

Scalars apply to every joint; `sized(n)` gives the per-joint form the loop uses.  The numbers (noise
standard deviations, quantisation steps, torque limits) are inputs of the compiled loop; what is
present, and the delay, are its structure.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from numbers import Integral

import numpy as np

MAX_DELAY_SAMPLES = 1000        # each period of delay keeps one sample of q, qd in the loop's state


@dataclass(frozen=True)
class Sampling:
    rate: float                           # [Hz] the controller runs at t_k = k / rate
    delay_samples: int = 0                # the controller at t_k reads the sensors of t_(k - delay)
    noise_q: object = None                # std of the noise on q [rad or m], a number or one per joint
    noise_qd: object = None               # std of the noise on qd [rad/s or m/s]
    resolution: object = None             # quantisation step of q [rad or m] (2 pi / counts per revolution)
    saturation: object = None             # |tau_i| <= saturation_i [N m or N], applied to the held torque
    seed: int = 0                         # of the noise generator (rrarm.sim.noise)

    def __post_init__(self):
        if isinstance(self.rate, bool) or not isinstance(self.rate, (int, float)) or not math.isfinite(self.rate) \
                or not self.rate > 0:
            raise ValueError(f"rate must be a positive number of Hz, got {self.rate!r}")
        for key, top in (("delay_samples", MAX_DELAY_SAMPLES), ("seed", 2**64 - 1)):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, Integral) or not 0 <= v <= top:
                raise ValueError(f"{key} must be an integer in [0, {top}], got {v!r}")
        for key, strict in (("noise_q", False), ("noise_qd", False), ("resolution", True), ("saturation", True)):
            v = getattr(self, key)
            if v is None:
                continue
            a = np.atleast_1d(np.asarray(v, dtype=float))
            if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)) or not np.all(a > 0 if strict else a >= 0):
                what = "positive" if strict else "non-negative"
                raise ValueError(f"{key} must be a {what} finite number or one per joint, got {v!r}")

    @property
    def period(self) -> float:
        return 1.0 / self.rate

    @property
    def noisy(self) -> bool:
        return self.noise_q is not None or self.noise_qd is not None

    def sized(self, n: int) -> "Sampling":
        """The same settings with every per-joint field a tuple of n numbers (noise: both or neither)."""
        def per_joint(key, value):
            if value is None:
                return None
            a = np.atleast_1d(np.asarray(value, dtype=float))
            if a.shape not in ((1,), (n,)):
                raise ValueError(f"{key} must be a number or {n} numbers (one per joint), got {a.size}")
            return tuple(float(v) for v in np.broadcast_to(a, (n,)))
        out = {k: per_joint(k, getattr(self, k)) for k in ("noise_q", "noise_qd", "resolution", "saturation")}
        if self.noisy:
            out = {**out, "noise_q": out["noise_q"] or (0.0,) * n, "noise_qd": out["noise_qd"] or (0.0,) * n}
        return replace(self, **out)

    def key(self) -> tuple:
        """What decides the compiled graph (the numbers are inputs)."""
        return ("sampling", int(self.delay_samples), self.noisy, self.resolution is not None)

    def sensor_numbers(self) -> np.ndarray:
        """The sensor's numbers as the loop's inputs, after the controller's: noise std of q and qd
        (when noisy), then the quantisation steps (when quantised); of a sized() Sampling."""
        parts = []
        if self.noisy:
            parts += [self.noise_q, self.noise_qd]
        if self.resolution is not None:
            parts.append(self.resolution)
        return np.concatenate([np.asarray(p, float) for p in parts]) if parts else np.zeros(0)

    def describe(self) -> dict:
        """The settings as plain data (SimResult.meta['control'])."""
        return {"rate": float(self.rate), "delay_samples": int(self.delay_samples), "noise_q": self.noise_q,
                "noise_qd": self.noise_qd, "resolution": self.resolution, "saturation": self.saturation,
                "seed": int(self.seed)}


def resolution_of(counts, joint_types) -> tuple:
    """Quantisation steps from encoder counts: 2 pi / counts for a revolute joint [rad], 1 / counts for
    a prismatic one [m] (counts per metre); counts a number or one per joint."""
    n = len(joint_types)
    c = np.broadcast_to(np.atleast_1d(np.asarray(counts, dtype=float)), (n,))
    return tuple(float((2.0 * math.pi if kind == "revolute" else 1.0) / ci) for kind, ci in zip(joint_types, c))


# -- the scenario side: simulation.control ------------------------------------------------------------
from typing import Annotated, Union  # noqa: E402

from pydantic import BeforeValidator, Field  # noqa: E402

from rrarm.model.spec_types import Number, Spec, Vector, _kind  # noqa: E402


def _integer(v):
    # an integer as YAML writes it (not true, not 1.5, not "1")
    if isinstance(v, Integral) and not isinstance(v, bool):
        return int(v)
    raise ValueError(f"must be an integer, got {_kind(v)}")


Integer = Annotated[int, BeforeValidator(_integer)]
PerJoint = Union[Number, Vector]


class NoiseSpec(Spec):
    q: PerJoint = Field(0.0, description="standard deviation of the noise on q [rad or m], one number or one per joint")
    qd: PerJoint = Field(0.0, description="standard deviation of the noise on qd [rad/s or m/s]")


class ControlSpec(Spec):
    """simulation.control: the controller runs at `rate` on sampled sensors (docs/sampled.md)."""

    rate: Number = Field(gt=0, description="control rate [Hz]; 1/rate a whole multiple of dt, output_dt of 1/rate")
    delay_samples: Integer = Field(0, ge=0, le=MAX_DELAY_SAMPLES, description="the controller at t_k reads the "
                                   "sensors of t_(k - delay_samples)")
    noise: NoiseSpec | None = Field(None, description="seeded Gaussian noise on q and qd (rrarm.sim.noise)")
    quantization: PerJoint | None = Field(None, description="encoder counts per revolution (revolute joints) or per "
                                          "metre (prismatic; per unit of q on a plant without a robot)")
    saturation: PerJoint | None = Field(None, description="|tau| limit per joint of the held torque [N m or N]")
    seed: Integer = Field(0, ge=0, le=2**64 - 1, description="seed of the noise generator")

    def build(self, plant) -> Sampling:
        """The Sampling of this spec for the plant (its n, and its robot's joint types for the
        quantisation); ValueError 'field: reason' for a per-joint list of another length."""
        n = plant.n
        robot = getattr(plant, "robot", None)
        types = robot.manifest["joint_types"] if robot is not None else ["prismatic"] * n
        fields = {"noise.q": self.noise.q if self.noise else None, "noise.qd": self.noise.qd if self.noise else None,
                  "quantization": self.quantization, "saturation": self.saturation}
        for key, v in fields.items():
            if v is not None and np.size(v) not in (1, n):
                raise ValueError(f"{key}: must be a number or {n} numbers (one per joint of the plant), got {np.size(v)}")
        for key in ("quantization", "saturation"):
            if fields[key] is not None and min(np.atleast_1d(fields[key])) <= 0:
                raise ValueError(f"{key}: must be positive, got {fields[key]}")
        for key in ("noise.q", "noise.qd"):
            if fields[key] is not None and min(np.atleast_1d(fields[key])) < 0:
                raise ValueError(f"{key}: must be >= 0, got {fields[key]}")
        resolution = None if self.quantization is None else resolution_of(self.quantization, types)
        return Sampling(self.rate, self.delay_samples, fields["noise.q"], fields["noise.qd"], resolution,
                        self.saturation, self.seed).sized(n)
