"""One entry per certificate a controller can name (rrarm.control.registry.Certificate), on the one
registry of rrarm.model.registry.  The entry declares what rrarm-verify reads about it:

- lemmas (required): the identities of the model its argument rests on, which derive proves per
  robot and records in its manifest (derive/lemmas.py).  The certificates are proved symbolically
  on rr's derivation (generated/rr/certificates.json); on another robot a certificate applies
  exactly when its lemmas hold there.  () when it rests on none (its plant is not a robot, or
  the argument uses nothing of the model);
- record: the certificate's record (title, V, Vdot, holds, conditions, ...), by default the one
  of certificates.json under the entry's name;
- conditions: further condition sets, ``(setting, law) -> [ConditionCheck]`` (the hyperstability
  tests of paper VII.A for the MRAC and the hybrid);
- check: a numeric check that stands in for a record, ``(setting) -> CertificateCheck`` (PID on
  the linear plant: its closed-loop poles).

A certificate no entry declares is "not certified" (its lemmas unknown), never silently applied.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar

from rrarm.model.registry import Entry, Registry, required
from rrarm.stability.certificates import ConditionCheck, certificate
from rrarm.stability.hyperstability import _linear_pid_loop, hyperstability_conditions

LEMMA_TEXT = {"regressor_identity": "Y theta = H qrdd + C qrd + G (eq. 21)",
              "regressor_identity_friction": "Y_f theta_f = H qrdd + C qrd + G + D qrd",
              "skew_symmetry": "Hdot - 2C skew-symmetric", "inertia_symmetric": "H = H^T"}


@dataclass(frozen=True)
class CertificateEntry(Entry):
    what: ClassVar[str] = "certificate"
    lemmas: object = required(f"the identities of the model its argument rests on ({', '.join(LEMMA_TEXT)}), a "
                              "tuple or (law) -> tuple; () when it rests on none")
    record: dict | None = None        # its record; None: the one of certificates.json under its name
    conditions: tuple = ()            # more condition sets: (setting, law) -> [ConditionCheck]
    check: Callable | None = None     # a numeric check instead of a record: (setting) -> CertificateCheck

    def validate(self) -> None:
        if not callable(self.lemmas):
            if not isinstance(self.lemmas, tuple):
                raise self.error("lemmas", f"must be a tuple of lemma names or a function, got {self.lemmas!r}")
            unknown = [k for k in self.lemmas if k not in LEMMA_TEXT]
            if unknown:
                raise self.error("lemmas", f"names {', '.join(map(repr, unknown))}: the lemmas are "
                                           f"{', '.join(LEMMA_TEXT)}")
        if self.check is not None and self.record is not None:
            raise self.error("check", "and a record exclude each other (a numeric check has no record)")
        if not all(callable(f) for f in self.conditions):
            raise self.error("conditions", "must be functions (setting, law) -> [ConditionCheck]")

    def lemmas_of(self, law) -> tuple:
        return tuple(self.lemmas(law) if callable(self.lemmas) else self.lemmas)

    def record_of(self) -> dict:
        return self.record if self.record is not None else certificate(self.name)


CERTIFICATES: Registry[CertificateEntry] = Registry(CertificateEntry)


def register_certificate(entry: CertificateEntry) -> CertificateEntry:
    return CERTIFICATES.register(entry)


def unregister_certificate(name: str) -> None:
    CERTIFICATES.unregister(name)


def lemma_conditions(entry: CertificateEntry, robot, law=None) -> list[ConditionCheck]:
    """The lemmas the certificate needs, as conditions on `robot` (none for rr, where the
    certificate itself was derived, or without a robot).  A lemma the manifest does not record is
    not proved."""
    if robot is None or robot.name == "rr":
        return []
    recorded = robot.manifest.get("lemmas")
    out = []
    for lemma in entry.lemmas_of(law):
        why = (f"the certificate is proved for rr; on robot {robot.name} it rests on this identity of the "
               "model (derive/lemmas.py)")
        if recorded is None or lemma not in recorded:
            value, met = f"not proved: {robot.name}'s manifest records no lemma {lemma!r} (run `make derive`)", False
        else:
            met = bool(recorded[lemma])
            value = f"proved by derive for {robot.name}" if met else f"refuted by derive for {robot.name}"
        out.append(ConditionCheck(f"lemma {lemma}: {LEMMA_TEXT[lemma]}", "holds", why, value, met, "certificate"))
    return out


# -- the built-in certificates ---------------------------------------------------------------------------
# Their joint-space arguments use only these identities of the model: V = 1/2 s^T H s (+ ...), Vdot: the C
# term cancels by skew-symmetry of Hdot - 2C (docs/design.md §3); the adaptive error dynamics
# H sdot + (C + D + K_D) s = Y theta_tilde need Y theta = H qrdd + C qrd + G (paper eq. 21), with D qrd when
# friction is in theta.  Operational space (docs/design.md §6): with a square, invertible task Jacobian J,
# M_x = J^-T H J^-1, V_x = J^-T (C - H J^-1 Jdot) J^-1 and Y_x = J^-T Y(q, qd, J^-1 xrd, J^-1 (xrdd - Jdot
# J^-1 xrd)) make Y_x theta = M_x xrdd + V_x xrd + G_x follow from eq. 21, M_x = M_x^T from H = H^T, and
# Mdot_x - 2 V_x = J^-T (Hdot - 2C) J^-1 + (A - A^T) skew from Hdot - 2C skew (derive/opspace.py proves
# this algebra on rr).
PD_LEMMAS = ("inertia_symmetric", "skew_symmetry")
ADAPTIVE = ("regressor_identity", "skew_symmetry")
TASK = ("regressor_identity", "skew_symmetry", "inertia_symmetric")


def _hybrid_lemmas(law) -> tuple:
    friction = getattr(law, "friction", False)
    return ("regressor_identity_friction" if friction else "regressor_identity", "skew_symmetry")


def _hyperstability(setting, law):
    return hyperstability_conditions(setting, getattr(law, "Q", None))


def _hyperstability_mrac(setting, law):
    return hyperstability_conditions(setting, getattr(law, "Q", None), with_pid=False)


for _entry in (
        CertificateEntry("pd_uncompensated", lemmas=PD_LEMMAS),
        CertificateEntry("pd_gravity_compensated", lemmas=PD_LEMMAS),
        CertificateEntry("computed_torque", lemmas=()),
        CertificateEntry("adaptive_joint_space_no_friction", lemmas=ADAPTIVE),
        CertificateEntry("adaptive_joint_space", lemmas=("regressor_identity_friction", "skew_symmetry")),
        CertificateEntry("hybrid_adaptive_pid", lemmas=_hybrid_lemmas, conditions=(_hyperstability,)),
        # the linear plant of eq. 25 (no robot), and the mass on a spring of eq. 16
        CertificateEntry("linear_mrac", lemmas=(), conditions=(_hyperstability_mrac,)),
        CertificateEntry("hybrid_linear_mrac_pid", lemmas=(), conditions=(_hyperstability,)),
        CertificateEntry("linear_pid_loop", lemmas=(), check=_linear_pid_loop),
        CertificateEntry("adaptive_operational_space", lemmas=TASK),
        CertificateEntry("adaptive_force_wall", lemmas=TASK),
        CertificateEntry("adaptive_force", lemmas=()),
        CertificateEntry("adaptive_force_unknown_stiffness", lemmas=())):
    register_certificate(_entry)
