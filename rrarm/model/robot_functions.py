"""The generated functions of a Robot, declared (so that help() and IDEs see them, with their
shapes): each calls the robot's compiled function (rrarm/model/native.py) at the robot's
parameters p.  n is robot.n; a ``*_batch`` twin takes N states stacked along a leading axis and
returns the results stacked the same way (``H_batch(Q (N, n)) -> (N, n, n)``).  Bad input (a wrong
shape, a NaN) raises ValueError naming the argument.

Functions that only some robots have -- ``pose`` (spatial robots), ``task_x``, ``task_J``,
``task_Jdot`` (robots with square task coordinates, docs/design.md §6) and ``Mx``, ``Vx``, ``Gx``,
``Yx`` (two revolute joints, paper eq. 13) -- are declared for every robot; on a robot whose
manifest does not list one, reading it raises MissingFunctionError (an AttributeError, so
``hasattr(robot, "pose")`` is False) naming the robot and what it lacks.  ``robot.has(name)``
asks the same question.
"""
from __future__ import annotations

from functools import update_wrapper


class MissingFunctionError(AttributeError):
    """A generated function that this robot does not have."""


class _Optional:
    """A method of the robots whose manifest lists the generated function `short`."""

    def __init__(self, fn, short: str, what: str):
        update_wrapper(self, fn)
        self.fn, self.short, self.what = fn, short, what

    def __get__(self, obj, cls=None):
        if obj is None:
            return self.fn                     # help(Robot) and IDEs see the function and its docstring
        if not obj.has(self.short):
            raise MissingFunctionError(f"robot {obj.name} has no generated function {self.short!r}: {self.what}")
        return self.fn.__get__(obj, cls)


def optional(short: str, what: str):
    """Declare a method that exists for the robots with the generated function `short`; `what`
    says which robots have it."""
    return lambda fn: _Optional(fn, short, what)


POSE = "the 4x4 tip pose is derived for spatial robots (planar robots: fk)"
TASK = ("task coordinates are derived for robots with as many task coordinates as joints "
        "(docs/design.md §6; the manifest's task entry says why not)")
JOINT_TERMS = "Coulomb friction and offsets exist for robots whose description declares them (docs/robots.md, Joint terms)"
OPSPACE = "the operational-space dynamics of eq. 13 are derived for two revolute joints without fixed angles"


class GeneratedFunctions:
    """Mixin of Robot: the generated functions bound to the robot's p (``self._fn``, ``self._p``)."""

    # -- dynamics: H(q) qdd + C(q, qd) qd + D qd + G(q) = tau (paper eq. 5) -------------------------
    def H(self, q):
        """H : (n, n) joint-space inertia at q (n,)."""
        return self._fn.H(q, self._p)

    def C(self, q, qd):
        """C : (n, n) Coriolis/centripetal matrix (Christoffel form; Hdot - 2C is skew)."""
        return self._fn.C(q, qd, self._p)

    def G(self, q):
        """G : (n,) gravity torque."""
        return self._fn.G(q, self._p)

    @property
    def D(self):
        """D : (n, n) viscous friction diag(d)."""
        return self._fn.D(self._p)

    @optional("F", JOINT_TERMS)
    def F(self, qd):
        """F : (n,) Coulomb friction and offsets, Fc_i tanh(qd_i / eps) + offset_i."""
        return self._fn.F(qd, self._p)

    def forward_dynamics(self, q, qd, tau):
        """qdd : (n,) = H^-1 (tau - C qd - D qd - G - F(qd)), by an LDL^T solve (F: zero unless declared)."""
        return self._fn.forward_dynamics(q, qd, tau, self._p)

    def inverse_dynamics(self, q, qd, qdd):
        """tau : (n,) = H qdd + C qd + D qd + G + F(qd)."""
        return self._fn.inverse_dynamics(q, qd, qdd, self._p)

    # -- the regressor: Y(q, qd, qrd, qrdd) theta = H qrdd + C qrd + G (paper eq. 21) --------------
    def Y(self, q, qd, qrd, qrdd):
        """Y : (n, len(theta)) with Y theta = H qrdd + C qrd + G."""
        return self._fn.Y(q, qd, qrd, qrdd, self._p)

    def Y_friction(self, q, qd, qrd, qrdd):
        """Y : (n, len(theta_friction)) with Y theta_friction = H qrdd + C qrd + G + D qrd + F(qd)."""
        return self._fn.Y_friction(q, qd, qrd, qrdd, self._p)

    def Y_b(self, q, qd, qrd, qrdd):
        """Y_b : (n, len(theta_b)) base regressor, full column rank: Y_b theta_b = Y theta."""
        return self._fn.Y_b(q, qd, qrd, qrdd, self._p)

    @property
    def theta(self):
        """theta : (len(theta_names),) the regressor's parameters for this robot's physical parameters."""
        return self._fn.theta(self._p)

    @property
    def theta_friction(self):
        """theta_friction : (len(theta_friction_names),) theta followed by d1..dn (and the declared
        Fc1..Fcn, offset1..offsetn: docs/robots.md, "Joint terms")."""
        return self._fn.theta_friction(self._p)

    @property
    def theta_b(self):
        """theta_b : (len(manifest['theta_b']),) the base (identifiable) parameters."""
        return self._fn.theta_b(self._p)

    # -- kinematics ----------------------------------------------------------------------------------
    def fk(self, q):
        """x : tip position, (2,) in the plane (planar robots) or (3,) in the base frame (spatial)."""
        return self._fn.fk(q, self._p)

    def J(self, q):
        """J : tip Jacobian; (2, n) dx/dq for planar robots, (6, n) [linear; angular] in the base
        frame for spatial ones."""
        return self._fn.J(q, self._p)

    def Jdot(self, q, qd):
        """Jdot : time derivative of J along qd; (2, n) for planar robots, (6, n) for spatial ones."""
        return self._fn.Jdot(q, qd, self._p)

    @optional("pose", POSE)
    def pose(self, q):
        """T : (4, 4) homogeneous transform of the tip frame in the base frame (spatial robots)."""
        return self._fn.pose(q, self._p)

    @optional("task_x", TASK)
    def task_x(self, q):
        """x : task coordinates that have a coordinate vector: (n,) on planar robots (the tip
        position; with 3 joints also the last link's angle), (3,) the tip position on spatial ones
        (a 6-joint arm's orientation is the pose's rotation, not a vector)."""
        return self._fn.task_x(q, self._p)

    @optional("task_J", TASK)
    def task_J(self, q):
        """J : (n, n) square Jacobian of the task coordinates ([linear; angular] rows of J for a
        6-joint arm)."""
        return self._fn.task_J(q, self._p)

    @optional("task_Jdot", TASK)
    def task_Jdot(self, q, qd):
        """Jdot : (n, n) time derivative of task_J along qd."""
        return self._fn.task_Jdot(q, qd, self._p)

    # -- operational space (eq. 13; two revolute joints) ---------------------------------------------
    @optional("Mx", OPSPACE)
    def Mx(self, q):
        """M_x : (2, 2) task-space inertia J^-T H J^-1 (eq. 13)."""
        return self._fn.Mx(q, self._p)

    @optional("Vx", OPSPACE)
    def Vx(self, q, qd):
        """V_x : (2, 2) task-space Coriolis/centripetal matrix J^-T (C - H J^-1 Jdot) J^-1."""
        return self._fn.Vx(q, qd, self._p)

    @optional("Gx", OPSPACE)
    def Gx(self, q):
        """G_x : (2,) task-space gravity force J^-T G."""
        return self._fn.Gx(q, self._p)

    @optional("Yx", OPSPACE)
    def Yx(self, q, qd, xrd, xrdd):
        """Y_x : (2, len(theta)) with Y_x theta = M_x xrdd + V_x xrd + G_x."""
        return self._fn.Yx(q, qd, xrd, xrdd, self._p)

    # -- batched forms: N states in one call, leading axis N -----------------------------------------
    def H_batch(self, q):
        """H : (N, n, n) at q (N, n)."""
        return self._fn.H_batch(q, self._p)

    def C_batch(self, q, qd):
        """C : (N, n, n) at q, qd (N, n)."""
        return self._fn.C_batch(q, qd, self._p)

    def G_batch(self, q):
        """G : (N, n) at q (N, n)."""
        return self._fn.G_batch(q, self._p)

    @optional("F", JOINT_TERMS)
    def F_batch(self, qd):
        """F : (N, n) at qd (N, n)."""
        return self._fn.F_batch(qd, self._p)

    def forward_dynamics_batch(self, q, qd, tau):
        """qdd : (N, n) at q, qd, tau (N, n)."""
        return self._fn.forward_dynamics_batch(q, qd, tau, self._p)

    def inverse_dynamics_batch(self, q, qd, qdd):
        """tau : (N, n) at q, qd, qdd (N, n)."""
        return self._fn.inverse_dynamics_batch(q, qd, qdd, self._p)

    def Y_batch(self, q, qd, qrd, qrdd):
        """Y : (N, n, len(theta)) at q, qd, qrd, qrdd (N, n)."""
        return self._fn.Y_batch(q, qd, qrd, qrdd, self._p)

    def Y_friction_batch(self, q, qd, qrd, qrdd):
        """Y : (N, n, len(theta_friction)) at q, qd, qrd, qrdd (N, n)."""
        return self._fn.Y_friction_batch(q, qd, qrd, qrdd, self._p)

    def Y_b_batch(self, q, qd, qrd, qrdd):
        """Y_b : (N, n, len(theta_b)) at q, qd, qrd, qrdd (N, n)."""
        return self._fn.Y_b_batch(q, qd, qrd, qrdd, self._p)

    def fk_batch(self, q):
        """x : (N, 2) or (N, 3) at q (N, n)."""
        return self._fn.fk_batch(q, self._p)

    def J_batch(self, q):
        """J : (N, 2, n) or (N, 6, n) at q (N, n)."""
        return self._fn.J_batch(q, self._p)

    def Jdot_batch(self, q, qd):
        """Jdot : (N, 2, n) or (N, 6, n) at q, qd (N, n)."""
        return self._fn.Jdot_batch(q, qd, self._p)

    @optional("pose", POSE)
    def pose_batch(self, q):
        """T : (N, 4, 4) at q (N, n)."""
        return self._fn.pose_batch(q, self._p)

    @optional("task_x", TASK)
    def task_x_batch(self, q):
        """x : (N, len(task_x)) at q (N, n)."""
        return self._fn.task_x_batch(q, self._p)

    @optional("task_J", TASK)
    def task_J_batch(self, q):
        """J : (N, n, n) at q (N, n)."""
        return self._fn.task_J_batch(q, self._p)

    @optional("task_Jdot", TASK)
    def task_Jdot_batch(self, q, qd):
        """Jdot : (N, n, n) at q, qd (N, n)."""
        return self._fn.task_Jdot_batch(q, qd, self._p)

    @optional("Mx", OPSPACE)
    def Mx_batch(self, q):
        """M_x : (N, 2, 2) at q (N, 2)."""
        return self._fn.Mx_batch(q, self._p)

    @optional("Vx", OPSPACE)
    def Vx_batch(self, q, qd):
        """V_x : (N, 2, 2) at q, qd (N, 2)."""
        return self._fn.Vx_batch(q, qd, self._p)

    @optional("Gx", OPSPACE)
    def Gx_batch(self, q):
        """G_x : (N, 2) at q (N, 2)."""
        return self._fn.Gx_batch(q, self._p)

    @optional("Yx", OPSPACE)
    def Yx_batch(self, q, qd, xrd, xrdd):
        """Y_x : (N, 2, len(theta)) at q, qd, xrd, xrdd (N, 2)."""
        return self._fn.Yx_batch(q, qd, xrd, xrdd, self._p)
