"""The hyperstability conditions rrarm-verify adds for the hybrid PID + MRAC and the linear-plant
MRAC (paper VII.A, eq. 26), and the numeric check of PID on the linear plant (eq. 25 + eq. 27).
The `setting` is rrarm.stability.verify.Setting."""
from __future__ import annotations

import math

import numpy as np

from rrarm.stability.certificates import NUMERIC_ERRORS, CertificateCheck, ConditionCheck, NotCheckable, _fmt


def _pid_of(controller):
    from rrarm.control import PID, ModelReference, Sum
    if isinstance(controller, ModelReference):
        controller = controller.inner
    if isinstance(controller, PID):
        return controller
    if isinstance(controller, Sum):
        for part in controller.parts:
            if isinstance(part, PID):
                return part
    return None


# -- hyperstability (paper VII) ---------------------------------------------------------------------
def _pr_text(r) -> str:
    return f"PR {'yes' if r.is_pr else 'no'}, SPR {'yes' if r.is_spr else 'no'}: {r.reason}"


def hyperstability_conditions(setting: Setting, Q=None, with_pid=True) -> list[ConditionCheck]:
    """positive_real on the MRAC error block (SPR) and, with the PID, on the hybrid error model of
    each joint: PR is the paper's eq. 26 (hyperstability), SPR what makes eps -> 0."""
    import control

    from rrarm.stability.linear import JointPID, hybrid_error_model, lyapunov_P
    from rrarm.stability import positive_real
    rm = setting.reference_model
    a_m1, a_m0 = (rm.a_m1, rm.a_m0) if rm is not None else (8.0, 25.0)
    Qm = np.eye(2) if Q is None else np.asarray(Q, float)
    q_text = "Q = I" if Q is None or np.allclose(Qm, np.eye(2)) else f"Q = {Qm.tolist()}"
    out = []
    A_m = np.array([[0.0, 1.0], [-a_m0, -a_m1]])
    b = np.array([[0.0], [1.0]])
    try:
        P = lyapunov_P(A_m, Qm)
        r = positive_real(control.ss(A_m, b, b.T @ P, 0.0))
        out.append(ConditionCheck(f"MRAC error block b^T P (sI - A_m)^-1 b ({q_text})", "strictly positive real",
                                  "hyperstability of the adaptive loop with eps -> 0 (paper VII.A)",
                                  _pr_text(r), r.is_spr, "hyperstability"))
    except (ValueError, *NUMERIC_ERRORS) as exc:
        out.append(ConditionCheck("MRAC error block", "strictly positive real", "", f"not checkable: {exc}"
                                  if isinstance(exc, NUMERIC_ERRORS) else str(exc), False, "hyperstability"))
    pid = _pid_of(setting.whole) if with_pid else None
    if pid is None:
        return out
    why_pr = "eq. 26: Z(s) positive real <=> the hybrid loop's linear block is hyperstable"
    why_spr = "strictly positive real: what the adaptive law needs for eps -> 0 (convergence)"
    for j in (1, 2):
        subject = f"hybrid error model, joint {j} (Table II{'' if _is_table_ii(pid) else ' replaced'}, {q_text})"
        if not (math.isclose(a_m1, 8.0) and math.isclose(a_m0, 25.0)):
            for req, why in (("positive real", why_pr), ("strictly positive real", why_spr)):
                out.append(ConditionCheck(subject, req, why, "hybrid_error_model is built for W_m of eq. 24 "
                                          f"(8, 25); the scenario has ({a_m1:g}, {a_m0:g}): not checked",
                                          False, "hyperstability"))
            continue
        joint = JointPID(position=pid.blocks[f"q{j}"], velocity=pid.blocks[f"qd{j}"])
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                r = positive_real(hybrid_error_model(joint, Qm))
        except (ValueError, *NUMERIC_ERRORS) as exc:
            for req, why in (("positive real", why_pr), ("strictly positive real", why_spr)):
                out.append(ConditionCheck(subject, req, why, f"not checkable: {exc}", False, "hyperstability"))
            continue
        out.append(ConditionCheck(subject, "positive real", why_pr, _pr_text(r), r.is_pr, "hyperstability"))
        out.append(ConditionCheck(subject, "strictly positive real", why_spr, _pr_text(r), r.is_spr,
                                  "hyperstability"))
    return out


def _is_table_ii(pid) -> bool:
    from rrarm.control import TABLE_II
    return all(pid.blocks[k] == TABLE_II[k] for k in TABLE_II)


def _linear_pid_loop(setting: Setting) -> CertificateCheck:
    """PID alone on the linear plant: the closed loop 1 - K(s) G_p(s) = 0 per joint, Hurwitz."""
    import control
    pid, plant = _pid_of(setting.controller), setting.plant
    conds = []
    s = control.tf("s")
    Gp = plant.b / (s**2 + plant.a1 * s + plant.a0)
    for j in (1, 2):
        # s * Ki/s of the velocity block is the constant Ki: cancel it (as rrarm.stability.linear does).
        why = "the linear loop is exponentially stable (bounded error for bounded r)"
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                K = control.minreal(pid.blocks[f"q{j}"].tf() + s * pid.blocks[f"qd{j}"].tf(), verbose=False)
                loop = control.minreal(control.feedback(Gp * K, 1, sign=1), verbose=False)
                poles = loop.poles()
            if not np.all(np.isfinite(poles)):
                raise NotCheckable("poles not finite")
            met, value = bool(np.all(poles.real < 0)), f"max Re pole {_fmt(poles.real.max())}"
        except (ValueError, *NUMERIC_ERRORS) as exc:
            met, value = False, f"not checkable: {exc}"
        conds.append(ConditionCheck(f"joint {j}: 1 - K(s) G_p(s) = 0", "Hurwitz", why, value, met, "runtime"))
    return CertificateCheck(setting.label, setting.type, "", "PID on the linear plant: closed-loop poles",
                            V="x^T P x (A^T P + P A = -I exists iff Hurwitz)", Vdot="-x^T x", holds=None,
                            conditions=tuple(conds), notes=("numeric check of the linear loop (eq. 25 + eq. 27)",))
