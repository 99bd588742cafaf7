"""Physical consistency of a robot's inertial parameters (docs/robots.md, "Physical consistency").

The manifest declares, per link, which parameters are its mass, centre of mass and inertia about
the centre of mass (``bodies``, emitted by derive/).  A parameter set is physical when, for every
link,

    m > 0,
    planar (one inertia, about the plane's normal):  I >= 0,
    spatial (the symmetric tensor I_C, principal moments l1 <= l2 <= l3):
        I_C positive semi-definite, l1 >= -tol, and the triangle inequality l1 + l2 >= l3 - tol,

with tol = INERTIA_RTOL * max(|l|) -- rounding of a tensor typed with a few digits, or of a
rotated or parallel-axis-shifted one, is not a refusal; a moment that is wrong by more than one
part in 10^9 of the largest is.  (The triangle inequality holds for every real mass distribution:
l1 + l2 - l3 = 2 * the mass's second moment along the principal axis of l3, >= 0; it implies l1 >= 0.)
Lengths, centres of mass along a planar link and friction keep their own sign rules
(the manifest's parameter_constraints).
"""
from __future__ import annotations

import numpy as np

INERTIA_RTOL = 1e-9
_TENSOR = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))     # xx xy xz yy yz zz


class PhysicalParameterError(ValueError):
    """A parameter set that no rigid body has; ``problem`` is 'link i (names): reason'."""

    def __init__(self, robot: str, problem: str):
        super().__init__(f"robot {robot}: {problem}")
        self.robot, self.problem = robot, problem


def _g(x: float) -> str:
    return f"{x:.6g}"


def body_problem(body: dict, values) -> str | None:
    """Why one link's parameters (a manifest 'bodies' entry; values by name) are not physical, or None."""
    i, mass = body["link"], float(values[body["mass"]])
    names = body["inertia"]
    if not mass > 0:
        return f"link {i} ({body['mass']}): mass must be positive, got {_g(mass)}"
    if len(names) == 1:
        inertia = float(values[names[0]])
        return None if inertia >= 0 else f"link {i} ({names[0]}): inertia must be non-negative, got {_g(inertia)}"
    tensor = np.empty((3, 3))
    for name, (r, c) in zip(names, _TENSOR):
        tensor[r, c] = tensor[c, r] = float(values[name])
    eig = np.linalg.eigvalsh(tensor)
    tol = INERTIA_RTOL * float(np.abs(eig).max())
    where = f"link {i} ({' '.join(names)})"
    if eig[0] < -tol:
        return f"{where}: inertia not positive semi-definite (eigenvalues {', '.join(map(_g, eig))})"
    if eig[0] + eig[1] < eig[2] - tol:
        return (f"{where}: inertia violates the triangle inequality of its principal moments "
                f"({_g(eig[0])} + {_g(eig[1])} < {_g(eig[2])})")
    return None


def physical_problem(manifest: dict, values) -> str | None:
    """The first link whose parameters (values: name -> number) are not physical, or None."""
    for body in manifest["bodies"]:
        problem = body_problem(body, values)
        if problem is not None:
            return problem
    return None


def check_physical(manifest: dict, values) -> None:
    """PhysicalParameterError naming the link and its parameters when values are not physical."""
    problem = physical_problem(manifest, values)
    if problem is not None:
        raise PhysicalParameterError(manifest["robot"], problem)


def check_vector(manifest: dict, p, what: str = "p") -> None:
    """The same check of a parameter vector in the order of manifest['parameters'] (a payload
    event's p); ValueError naming `what`."""
    names = manifest["parameters"]
    a = np.asarray(p, dtype=float).ravel()
    if a.shape != (len(names),):
        raise ValueError(f"{what} must have {len(names)} entries (the parameters of robot {manifest['robot']}), "
                         f"got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite")
    for name, value in zip(names, a):
        rule = manifest["parameter_constraints"][name]
        if rule == "positive" and not value > 0 or rule == "nonnegative" and not value >= 0:
            need = "positive" if rule == "positive" else "non-negative"
            raise ValueError(f"{what}: {name} must be {need}, got {_g(value)}")
    problem = physical_problem(manifest, dict(zip(names, a)))
    if problem is not None:
        raise ValueError(f"{what}: {problem}")
