"""Robot description as symbols: a planar serial chain of revolute and prismatic joints in the
vertical plane (docs/conventions.md, docs/robots.md).

Conventions: gravity g along -y; link i has length L_i, mass m_i, centre of mass at lc_i from its
origin along the link, inertia I_i about its centre of mass and viscous joint friction d_i.  The
absolute angle of link i is phi_i = sum of the revolute q_j (j <= i) plus the fixed angles of
joints 1..i.  A revolute joint i turns link i about the previous link's tip; a prismatic joint i
slides link i's origin by q_i from the previous link's tip along phi_i.  So every point of the arm
is a sum of segments rho_a e(phi_a) (e(phi) = (cos phi, sin phi)), with rho_a = L_a for a revolute
link, q_a + L_a for a prismatic one, and lc_i (q_i + lc_i) for the centre of mass of link i.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

JOINT_TYPES = ("revolute", "prismatic")


@dataclass(frozen=True)
class PlanarChain:
    """Symbols of an n-link planar chain.  Build with :func:`planar_chain`."""

    n: int
    q: sp.Matrix      # (n, 1) joint coordinates (angles [rad] or displacements [m])
    qd: sp.Matrix     # (n, 1) joint velocities
    m: tuple          # masses m_1..m_n
    L: tuple          # link lengths
    lc: tuple         # centre-of-mass distances
    I: tuple          # inertias about the centres of mass
    d: tuple          # viscous friction coefficients
    g: sp.Symbol      # gravitational acceleration
    joints: tuple = ()     # "revolute" | "prismatic" per joint (default: all revolute)
    angles: tuple = ()     # fixed angle per joint (sympy numbers; default 0)
    # The joint terms a description declares (derive/joints.py); empty when not declared.
    Im: tuple = ()         # rotor inertias (armature, motor side)
    gear: tuple = ()       # gear ratios: the reflected armature is Im_i gear_i^2
    Fc: tuple = ()         # Coulomb friction, F_c tanh(qd / eps)
    offset: tuple = ()     # constant offset torques
    eps: tuple = ()        # (eps,) with Coulomb friction

    @property
    def parameters(self) -> tuple:
        """Physical parameters in the order of the generated functions' input ``p``:
        m1..mn, L1..Ln, lc1..lcn, I1..In, g, d1..dn (for RR: m1 m2 L1 L2 lc1 lc2 I1 I2 g d1 d2),
        then the declared joint terms Im, gear, Fc, offset, eps (derive/joints.py)."""
        return (*self.m, *self.L, *self.lc, *self.I, self.g, *self.d, *self.Im, *self.gear, *self.Fc,
                *self.offset, *self.eps)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.parameters)

    def revolute(self, i: int) -> bool:
        return self.joints[i] == "revolute"

    def phi(self, i: int) -> sp.Expr:
        """Absolute angle of link i (0-based) from +x."""
        return sum((self.q[j] for j in range(i + 1) if self.revolute(j)), sp.S.Zero) + sum(self.angles[: i + 1], sp.S.Zero)

    def rho(self, a: int, i: int) -> sp.Expr:
        """Length of segment a on the way to link i's centre of mass (a <= i)."""
        base = self.lc[a] if a == i else self.L[a]
        return base if self.revolute(a) else self.q[a] + base

    def vector(self, name: str) -> sp.Matrix:
        """A fresh (n, 1) vector of real symbols name1..namen (e.g. 'qrd', 'qrdd')."""
        return sp.Matrix(sp.symbols(f"{name}1:{self.n + 1}", real=True))


def exact_angle(value: float) -> sp.Expr:
    """A fixed joint angle as a sympy number: multiples of pi/12 exactly (so a right angle gives
    cos = 0, not 6e-17), anything else as a Float."""
    k = round(value / (sp.pi.evalf() / 12))
    if abs(float(k * sp.pi / 12) - value) <= 1e-12 * max(1.0, abs(value)):
        return k * sp.pi / 12
    return sp.Float(value)


def planar_chain(n: int, joints: tuple | None = None, angles: tuple | None = None,
                 terms: tuple = ()) -> PlanarChain:
    """The symbols of an n-link planar chain (n >= 1); all revolute unless ``joints`` says; with
    the joint terms of the kinds ``terms`` ('armature', 'coulomb', 'offset'; derive/joints.py)."""
    if n < 1:
        raise ValueError(f"a chain needs at least one link, got n={n}")
    joints = tuple(joints) if joints is not None else ("revolute",) * n
    angles = tuple(exact_angle(float(a)) for a in angles) if angles is not None else (sp.S.Zero,) * n
    if len(joints) != n or len(angles) != n or any(j not in JOINT_TYPES for j in joints):
        raise ValueError(f"need {n} joint types out of {JOINT_TYPES} and {n} angles, got {joints}, {angles}")

    def syms(name, **kw):
        return tuple(sp.symbols(f"{name}1:{n + 1}", **kw))

    return PlanarChain(
        n=n,
        q=sp.Matrix(syms("q", real=True)),
        qd=sp.Matrix(syms("qd", real=True)),
        m=syms("m", positive=True),
        L=syms("L", positive=True),
        lc=syms("lc", positive=True),
        I=syms("I", nonnegative=True),
        d=syms("d", nonnegative=True),
        g=sp.Symbol("g", nonnegative=True),
        joints=joints,
        angles=angles,
        Im=syms("Im", nonnegative=True) if "armature" in terms else (),
        gear=syms("gear", positive=True) if "armature" in terms else (),
        Fc=syms("Fc", nonnegative=True) if "coulomb" in terms else (),
        offset=syms("offset", real=True) if "offset" in terms else (),
        eps=(sp.Symbol("eps", positive=True),) if "coulomb" in terms else (),
    )


def chain_of(description) -> PlanarChain:
    """The chain of a derive.description.RobotDescription."""
    return planar_chain(description.n, description.joint_types, [link.angle for link in description.links],
                        description.terms.declared)
