"""The adaptive parts of a run: theta_hat, the plant's true theta, and their base (identifiable)
combinations (docs/design.md §2, docs/robots.md "Base parameters")."""
from __future__ import annotations

import re

import numpy as np

THETA_HAT = re.compile(r"theta_hat(\d+)$")
FRICTION_NAMES = ("d1", "d2")


# -- base parameters ----------------------------------------------------------------------------
def base_names() -> list[str]:
    """The base combinations as written in generated/rr/manifest.json, e.g. 'theta1 + theta2 + theta5'."""
    from rrarm.model.generated import manifest
    return list(manifest()["theta_b"])


def base_matrix() -> np.ndarray:
    """B : (5, 9), theta_b = B theta, read from the manifest's theta_b strings by
    rrarm.model.base_parameters (docs/design.md §2: theta1+theta2+theta5, theta3+theta6, theta4, theta7+theta8,
    theta9).  Then Y theta = Y_b B theta.  A copy: callers may modify it."""
    from rrarm.model.base_parameters import base_matrix as cached
    return np.array(cached(), float)


def base_of(theta) -> np.ndarray:
    """Base parameters of theta : (..., 9) -> (..., 5).  With the friction pair, (..., 11) -> (..., 7):
    the five combinations followed by d1, d2 (which are identifiable by themselves)."""
    theta = np.asarray(theta, float)
    B = base_matrix()
    n = B.shape[1]
    if theta.shape[-1] == n:
        return theta @ B.T
    if theta.shape[-1] == n + 2:
        return np.concatenate([theta[..., :n] @ B.T, theta[..., n:]], axis=-1)
    raise ValueError(f"theta must have {n} or {n + 2} entries in its last axis, got shape {theta.shape}")


# -- the adaptive parts of a result ------------------------------------------------------------------
def theta_hat_of(result) -> np.ndarray | None:
    """(N, 9) or (N, 11): the controller states named theta_hat1.. in index order; None if absent."""
    found = {}
    for j, name in enumerate(result.xc_names):
        m = THETA_HAT.match(name)
        if m and int(m.group(1)) not in found:
            found[int(m.group(1))] = j
    if not found:
        return None
    n = max(found)
    if sorted(found) != list(range(1, n + 1)):
        raise ValueError(f"theta_hat states are not contiguous: {sorted(found)}")
    return result.xc[:, [found[k] for k in range(1, n + 1)]]


def _is_arm(result) -> bool:
    from rrarm.model.arm import ArmParameters
    return result.p.ndim == 2 and result.p.shape[1] == len(ArmParameters.names())


def true_theta(result, n: int = 9) -> np.ndarray | None:
    """(N, n) eq. 22 (n = 9), or with d1, d2 appended (n = 11), of the plant's true parameters at
    each sample; None when the plant is not the arm."""
    if not _is_arm(result):
        return None
    from rrarm.model.arm import ArmParameters, RRArm
    rows, inverse = np.unique(result.p, axis=0, return_inverse=True)
    per_row = []
    for row in rows:
        arm = RRArm(ArmParameters(*row))
        per_row.append(arm.theta_friction if n == 11 else arm.theta)
    return np.asarray(per_row)[np.ravel(inverse)]


def theta_names(n: int = 9) -> list[str]:
    return [f"theta{i + 1}" for i in range(9)] + (list(FRICTION_NAMES) if n == 11 else [])


def base_labels(n: int = 9) -> list[str]:
    return base_names() + (list(FRICTION_NAMES) if n == 11 else [])


def base_error_history(result) -> np.ndarray | None:
    """(N,) ||base_of(theta_hat(t)) - theta_b(t)|| / ||theta_b(t)||, or None (no theta_hat / not the arm)."""
    hat = theta_hat_of(result)
    true = None if hat is None else true_theta(result, hat.shape[1])
    if true is None:
        return None
    bh, bt = base_of(hat), base_of(true)
    return np.linalg.norm(bh - bt, axis=1) / np.linalg.norm(bt, axis=1)


def _estimate(hat: np.ndarray, true: np.ndarray | None, names: list[str]) -> dict:
    """Estimate vs truth: error = hat - true, abs_error = |error|, rel_error = |error| / |true|
    (None where true = 0), error_norm = ||error||_2, relative_error = ||error||_2 / ||true||_2."""
    out = {"names": names, "estimate": hat, "true": true}
    if true is None:
        return out
    err = hat - true
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(true != 0, np.abs(err) / np.abs(true), np.nan)
    norm_true = np.linalg.norm(true)
    out.update({"error": err, "abs_error": np.abs(err), "rel_error": rel, "error_norm": np.linalg.norm(err),
                "relative_error": np.linalg.norm(err) / norm_true if norm_true > 0 else np.nan})
    return out


def _parameters_at(hat: np.ndarray, true: np.ndarray | None, i: int) -> dict:
    """{'theta': ..., 'base_parameters': ...} at sample i (see _estimate)."""
    n = hat.shape[1]
    return {"theta": _estimate(hat[i], None if true is None else true[i], theta_names(n)),
            "base_parameters": _estimate(base_of(hat[i]), None if true is None else base_of(true[i]),
                                         base_labels(n))}
