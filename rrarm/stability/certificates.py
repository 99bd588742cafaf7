"""The Lyapunov certificates as data: generated/rr/certificates.json, proved by
derive/certificates/ (the runtime never imports sympy), checked against the manifest before it is
read; the result records of a check (ConditionCheck, CertificateCheck); and the small evaluator of
the records' requirements (their expressions: rrarm.model.expressions).  Which certificate a
controller names, and the lemmas it rests on: rrarm.stability.certificate_registry."""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from rrarm.model import expressions

FILENAME = "certificates.json"
FORMAT = 1
_TOL = 1e-12


class CertificatesUnavailable(RuntimeError):
    """generated/rr/certificates.json is missing, of another format, or stale."""


# -- the certificates as data ---------------------------------------------------------------------
def certificates_path() -> Path:
    from rrarm.model.generated import robot_folder
    return robot_folder("rr") / FILENAME


def certificates_hash(root: Path, files: list[str]) -> str:
    """The rule of derive/certificates/emit.py::input_hash: sha256 over (path, contents)."""
    h = hashlib.sha256()
    for name in files:
        h.update(name.encode() + b"\0" + (root / name).read_bytes() + b"\0")
    return h.hexdigest()


@lru_cache(maxsize=1)
def load_certificates() -> dict:
    """The document of generated/rr/certificates.json, after rrarm.model.generated.manifest() has
    checked every file of generated/rr/ against its sha256 (certificates.json among them); in a
    source checkout (derive/ beside generated/) it must be fresh: its inputs still hash to its input_hash."""
    from rrarm.model.generated import GeneratedCodeError, manifest
    path = certificates_path()
    regenerate = "run `python -m derive.certificates --out generated/rr`"
    try:
        # certificates.json is one of the files manifest.json hashes: a hand edit (turning
        # "K_D + D" into "-K_D - D") must not certify anything.
        manifest("rr")
    except GeneratedCodeError as exc:
        raise CertificatesUnavailable(str(exc)) from None
    except (OSError, ValueError, KeyError) as exc:      # a manifest.json that is not the expected JSON
        raise CertificatesUnavailable(f"{path.parent / 'manifest.json'} is unreadable ({type(exc).__name__}: "
                                      f"{exc}): run `make derive`") from None
    if not path.is_file():
        raise CertificatesUnavailable(f"{path} is missing: {regenerate}")
    doc = json.loads(path.read_text())
    if doc.get("format") != FORMAT:
        raise CertificatesUnavailable(f"{path} has format {doc.get('format')}, expected {FORMAT}: {regenerate}")
    root = path.parent.parent.parent          # generated/rr/certificates.json -> the project root
    if (root / "derive" / "certificates").is_dir():
        files = doc["inputs"]
        missing = [f for f in files if not (root / f).is_file()]
        if missing or certificates_hash(root, files) != doc["input_hash"]:
            raise CertificatesUnavailable(f"{path} is stale (derive/ changed since it was written): {regenerate}")
    return doc


def certificate(name: str) -> dict:
    certs = load_certificates()["certificates"]
    if name not in certs:
        raise KeyError(f"no certificate {name!r} in {certificates_path()}")
    return certs[name]


# -- results ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConditionCheck:
    """One condition with the scenario's numbers: met True / False, or None when it cannot be
    checked before simulating (a trajectory assumption, reported, not counted as a failure)."""

    subject: str
    requirement: str
    why: str
    value: str
    met: bool | None
    source: str = "certificate"        # "certificate" | "holds_when" | "hyperstability" | "runtime"

    @property
    def text(self) -> str:
        return f"{self.subject} {self.requirement}"


@dataclass(frozen=True)
class CertificateCheck:
    """A certificate (or a runtime check) for one controller of a scenario."""

    label: str                         # "controller" or the compare key
    controller: str                    # the controller's type
    certificate: str                   # name in certificates.json ("" when there is none)
    title: str
    V: str = ""
    Vdot: str = ""
    holds: bool | None = None          # the identity Vdot == expected (None: no symbolic identity)
    residual: str = "0"
    conditions: tuple = ()
    notes: tuple = ()
    available: bool = True             # False: no certificate exists for this controller

    @property
    def failures(self) -> list[str]:
        out = []
        if not self.available:
            out.append(f"no certificate for controller type {self.controller!r}")
        needs_when = self.holds is False
        when = [c for c in self.conditions if c.source == "holds_when"]
        if needs_when and not when:
            out.append(f"Vdot - expected = {self.residual}")
        for c in self.conditions:
            if c.met is False:
                if c.source == "holds_when":
                    out.append(f"Vdot has the extra term {self.residual}, and {c.text} is not met ({c.value})")
                else:
                    out.append(f"{c.text}: not met ({c.value})")
        return out

    @property
    def ok(self) -> bool:
        return not self.failures


# -- numbers for the conditions ---------------------------------------------------------------------
evaluate = expressions.evaluate       # the records' expressions ("K_D + D", "-lam", "g*sqrt(...)")


def _fmt(x) -> str:
    return f"{x:.4g}"


class NotCheckable(ArithmeticError):
    """A condition whose numbers overflow (an entry of 1e308): no finite eigenvalues to compare."""


# What a scenario's extreme numbers (a gain of 1e308) raise in the linear algebra of a condition:
# the condition is then one row "not checkable", not met.
NUMERIC_ERRORS = (np.linalg.LinAlgError, NotCheckable, FloatingPointError, OverflowError, ZeroDivisionError)


def _finite(M) -> np.ndarray:
    M = np.atleast_2d(np.asarray(M, float))
    if not np.all(np.isfinite(M)):
        raise NotCheckable("the matrix has non-finite entries (an overflow of the scenario's numbers)")
    return M


def _eigs(M, symmetric: bool) -> np.ndarray:
    """Eigenvalues of a finite matrix, computed on M / max|M| (so 1e308 I is 1e308, not an overflow);
    NotCheckable when they are not finite or LAPACK does not converge."""
    M = _finite(M)
    scale = float(np.abs(M).max()) if M.size else 0.0
    S = M / scale if scale > 0 else M
    try:
        lam = np.linalg.eigvalsh((S + S.T) / 2) if symmetric else np.linalg.eigvals(S)
    except np.linalg.LinAlgError as exc:
        raise NotCheckable(f"eigenvalues not computable ({exc})") from None
    with np.errstate(over="ignore", invalid="ignore"):
        lam = lam * scale if scale > 0 else lam
    values = np.concatenate([np.real(lam), np.imag(lam)])
    if not np.all(np.isfinite(values)):
        raise NotCheckable(f"eigenvalues not finite (entries up to {_fmt(scale)})")
    return lam


def _eigs_sym(M):
    return _eigs(M, symmetric=True)


def requirement_met(requirement: str, M, bound=None) -> tuple[bool, str]:
    """(met, what was found) for a numeric matrix or scalar.  Numbers that overflow (non-finite
    entries or eigenvalues, a LAPACK failure) are not a certificate: (False, "not checkable: ...")."""
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            return _requirement_met(requirement, M, bound)
    except NotCheckable as exc:
        return False, f"not checkable: {exc}"


def _requirement_met(requirement: str, M, bound=None) -> tuple[bool, str]:
    M = np.atleast_2d(np.asarray(M, float))
    scale = max(1.0, float(np.abs(M).max())) if M.size else 1.0
    if requirement in ("positive definite", "symmetric positive definite", "positive semidefinite"):
        lam = _eigs_sym(M)
        sym_ok = bool(np.allclose(M, M.T, rtol=0, atol=_TOL * scale))
        if requirement == "positive semidefinite":
            met = lam.min() >= -_TOL * scale
        else:
            met = lam.min() > _TOL * scale
        if requirement == "symmetric positive definite" and not sym_ok:
            return False, "not symmetric"
        return bool(met), f"min eig {_fmt(lam.min())}"
    if requirement == "> 0":
        v = float(_finite(M).ravel()[0]) if M.size == 1 else None
        if v is None:
            lam = _eigs_sym(M)
            return bool(lam.min() > 0), f"min eig {_fmt(lam.min())}"
        return v > 0, _fmt(v)
    if requirement == "Hurwitz":
        ev = _eigs(M, symmetric=False)
        return bool(np.all(ev.real < 0)), f"max Re eig {_fmt(ev.real.max())}"
    if requirement == "zero":
        return bool(np.all(M == 0)), "0" if np.all(M == 0) else f"max |.| {_fmt(np.abs(M).max())}"
    if requirement == "min eigenvalue >":
        if bound is not None and not math.isfinite(bound):
            raise NotCheckable(f"the bound is not finite ({bound})")
        lam = _eigs_sym(M)
        return bool(lam.min() > bound), f"min eig {_fmt(lam.min())} vs bound {_fmt(bound)}"
    raise ValueError(f"unknown requirement {requirement!r}")
