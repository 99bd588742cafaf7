"""Dynamics per call: generated C, rrarm from Python, CasADi, lambdify and Pinocchio, same arm.

Quantities: H (inertia), C (Coriolis), G (gravity), Y (regressor), forward and inverse dynamics
of the RR arm with the paper's default parameters (docs/design.md §2).  Candidates, all timed in the
same run:

- C loop: bench/c/dynamics_loop.c over generated/rr/rrarm_rr_dynamics.c, gcc -O3, 10^6 calls over 65536
  varying states (built into a temporary folder on every run: it takes a second);
- Pinocchio C++: the same loop over pinocchio::crba / computeCoriolisMatrix /
  computeGeneralizedGravity / computeJointTorqueRegressor / aba / rnea (bench/cpp/pinocchio_loop.cpp,
  against the headers and libpinocchio_default of the `pin` wheel; ~30 s to build, so cached by
  hash under $XDG_CACHE_HOME/rrarm/bench/);
- rrarm Python: ``arm.H(q)`` etc. on ``rrarm.RRArm()`` (the compiled CPython binding);
- rrarm batch: ``arm.H_batch(Q)`` etc. for N = 10000 states, per state;
- CasADi: the generic Python call of the same serialized Function, ``load_function('H')(q, p)``;
- lambdify: ``sympy.lambdify(..., 'numpy')`` of derive.pipeline.derive_chain(2)'s expressions;
- Pinocchio Python: ``pin.crba`` etc. on the same arm built in pin's Python API.
"""
from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ._common import BENCH_DIR, ROOT, Candidate, Section, cache_dir, digest, fmt_ns, fmt_ratio, markdown_table, met, time_calls

ORDER = 10

QUANTITIES = ("H", "C", "G", "Y", "forward_dynamics", "inverse_dynamics")
PIN_NAMES = {"H": "crba", "C": "computeCoriolisMatrix", "G": "computeGeneralizedGravity",
             "Y": "computeJointTorqueRegressor", "forward_dynamics": "aba", "inverse_dynamics": "rnea"}
BATCH_N = 10_000
BATCH_TARGET_NS = 30.0
GENERATED = ROOT / "generated" / "rr"


def add_arguments(group) -> None:
    group.add_argument("--pinocchio-cpp", choices=("linked", "header-only", "off"), default="linked",
                       help="Pinocchio C++ loop: against libpinocchio_default (default, ~30 s build, cached), "
                            "header-only (templates inlined at -O3, ~3 min build, cached), or off")
    group.add_argument("--calls", type=int, default=None, help="calls per C loop (default 10^6, 2*10^5 with --quick)")


# -- the arm, in pin's Python API ------------------------------------------------------------
def pinocchio_model(p):
    """The RR arm in Pinocchio: two revolute-Z joints, links along x, joint 2 at (L1, 0, 0),
    gravity (0, -g, 0); link i has mass m_i, centre of mass (lc_i, 0, 0) and rotational inertia
    diag(0, I_i, I_i) about it (a thin rod along x; only I_zz enters the planar dynamics)."""
    import pinocchio as pin

    m1, m2, L1, _L2, lc1, lc2, I1, I2, g = p[:9]
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "joint1")
    model.appendBodyToJoint(j1, pin.Inertia(m1, np.array([lc1, 0.0, 0.0]), np.diag([0.0, I1, I1])), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([L1, 0.0, 0.0])), "joint2")
    model.appendBodyToJoint(j2, pin.Inertia(m2, np.array([lc2, 0.0, 0.0]), np.diag([0.0, I2, I2])), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, -g, 0.0])
    return model


# -- compiled loops ----------------------------------------------------------------------------
def _cc() -> str:
    return os.environ.get("CC") or "gcc"


def build_c_loop(folder: Path) -> tuple[Path | None, str]:
    exe = folder / "dynamics_loop"
    cmd = [_cc(), "-O3", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-Wall", "-Werror", f"-I{BENCH_DIR / 'c'}", f"-I{GENERATED}",
           str(BENCH_DIR / "c" / "dynamics_loop.c"), str(GENERATED / "rrarm_rr_dynamics.c"), "-o", str(exe), "-lm"]
    if shutil.which(cmd[0]) is None:
        return None, f"C compiler '{cmd[0]}' not found"
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        return None, f"build failed: {proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else proc.returncode}"
    return exe, " ".join(cmd[:4])


def _pin_prefix() -> Path | None:
    import pinocchio

    for parent in Path(pinocchio.__file__).resolve().parents:
        if (parent / "include" / "pinocchio" / "algorithm" / "crba.hpp").is_file():
            return parent
    return None


def _eigen_include(prefix: Path) -> Path | None:
    candidates = [prefix / "include" / "eigen3", prefix / "include"]
    try:
        import casadi
        candidates.append(Path(casadi.__file__).parent / "include" / "eigen3")   # the casadi wheel vendors Eigen 3.4
    except ImportError:
        pass
    candidates += [Path("/usr/include/eigen3"), Path("/usr/local/include/eigen3")]
    return next((c for c in candidates if (c / "Eigen" / "Core").is_file()), None)


def build_pinocchio_loop(mode: str) -> tuple[Path | None, str]:
    """The Pinocchio C++ loop, built once per (sources, compiler, flags, Pinocchio) and cached."""
    if mode == "off":
        return None, "switched off with --pinocchio-cpp off"
    try:
        import pinocchio
    except ImportError:
        return None, "pin is not installed"
    cxx = os.environ.get("CXX") or "g++"
    if shutil.which(cxx) is None:
        return None, f"C++ compiler '{cxx}' not found"
    prefix = _pin_prefix()
    if prefix is None:
        return None, "the pin wheel ships no Pinocchio headers"
    eigen = _eigen_include(prefix)
    if eigen is None:
        return None, "no Eigen headers found (pin wheel, casadi wheel, /usr/include/eigen3)"
    src = BENCH_DIR / "cpp" / "pinocchio_loop.cpp"
    flags = ["-O3", "-DNDEBUG", "-std=c++17", "-w",
             # The compile definitions of CMake's pinocchio::pinocchio_headers target.
             "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
             "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
             f"-I{BENCH_DIR / 'c'}", f"-I{prefix / 'include'}", f"-I{eigen}"]
    libs: list[str] = []
    if mode == "linked":
        flags.append("-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION")
        libs = [f"-L{prefix / 'lib'}", f"-Wl,-rpath,{prefix / 'lib'}", "-lpinocchio_default"]
    version = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout
    key = digest(src.read_bytes(), (BENCH_DIR / "c" / "loop_common.h").read_bytes(),
                 (BENCH_DIR / "c" / "timing.h").read_bytes(), (BENCH_DIR / "c" / "states.h").read_bytes(),
                 " ".join(flags + libs),
                 version, pinocchio.__version__, mode)
    folder = cache_dir(f"pinocchio-{mode}-{key}")
    exe = folder / "pinocchio_loop"
    what = f"{mode} build, {pinocchio.__version__}, Eigen from {eigen}"
    if exe.is_file():
        return exe, what + " (cached)"
    print(f"(building the Pinocchio C++ loop, {mode}: about {'30 s' if mode == 'linked' else '3 min'}, once; "
          f"cached in {folder})", file=sys.stderr, flush=True)
    tmp = folder / f"pinocchio_loop.tmp{os.getpid()}"
    proc = subprocess.run([cxx, *flags, str(src), "-o", str(tmp), *libs], capture_output=True, text=True)
    if proc.returncode != 0:
        err = [ln for ln in proc.stderr.splitlines() if "error" in ln][:1] or proc.stderr.splitlines()[-1:]
        return None, f"build failed: {err[0] if err else proc.returncode}"
    os.replace(tmp, exe)
    return exe, what


def run_loop(exe: Path, calls: int) -> dict[str, tuple[float, float]]:
    """{quantity: (ns per call, checksum)} from one run of a loop binary (one repetition)."""
    out = subprocess.run([str(exe), str(calls), "1"], capture_output=True, text=True, check=True).stdout
    result = {}
    for line in out.splitlines():
        name, ns, checksum = line.split()
        result[name] = (float(ns), float(checksum))
    return result


def time_loops(exes: dict[str, Path], calls: int, repeats: int) -> tuple[dict, dict]:
    """Median ns per call of each loop binary, the binaries run alternately ``repeats`` times."""
    samples: dict[str, dict[str, list[float]]] = {k: {} for k in exes}
    checksums: dict[str, dict[str, float]] = {k: {} for k in exes}
    failed: set[str] = set()
    for _ in range(repeats):
        for key, exe in exes.items():
            if key in failed:
                continue
            try:
                result = run_loop(exe, calls)
            except (subprocess.CalledProcessError, OSError, ValueError) as exc:
                print(f"(loop {exe} failed: {exc}; its column stays empty)", file=sys.stderr, flush=True)
                failed.add(key)
                continue
            for name, (ns, checksum) in result.items():
                samples[key].setdefault(name, []).append(ns)
                checksums[key][name] = checksum
    medians = {k: {n: statistics.median(v) for n, v in s.items()} for k, s in samples.items() if k not in failed}
    return medians, checksums


# -- Python candidates ------------------------------------------------------------------------
def lambdified():
    """sympy.lambdify(..., 'numpy') of the derived expressions, with the same call shapes as
    RRArm (q, qd, ... as arrays, p the parameter vector).  forward_dynamics is composed the way a
    user would: lambdified H, C, G and np.linalg.solve."""
    import sympy as sp

    from derive.pipeline import derive_chain

    d = derive_chain(2)
    c, dyn, reg = d.chain, d.dynamics, d.regressor
    q, qd, par = list(c.q), list(c.qd), list(c.parameters)
    qdd = [sp.Symbol(f"qdd{i + 1}") for i in range(c.n)]
    fH = sp.lambdify([q, par], dyn.H, "numpy")
    fC = sp.lambdify([q, qd, par], dyn.C, "numpy")
    fG = sp.lambdify([q, par], dyn.G.T, "numpy")        # (1, 2): [0] is the (2,) vector
    fD = sp.lambdify([par], dyn.D, "numpy")
    fY = sp.lambdify([q, qd, list(reg.qrd), list(reg.qrdd)], reg.Y, "numpy")
    tau = dyn.H * sp.Matrix(qdd) + (dyn.C + dyn.D) * c.qd + dyn.G
    fID = sp.lambdify([q, qd, qdd, par], tau.T, "numpy")

    def G(q, p):
        return fG(q, p)[0]

    def forward_dynamics(q, qd, tau, p):
        return np.linalg.solve(fH(q, p), tau - (fC(q, qd, p) + fD(p)) @ qd - fG(q, p)[0])

    def inverse_dynamics(q, qd, qdd, p):
        return fID(q, qd, qdd, p)[0]

    return {"H": fH, "C": fC, "G": G, "Y": fY, "forward_dynamics": forward_dynamics, "inverse_dynamics": inverse_dynamics}


def run(args):
    import rrarm
    from rrarm.model.generated import load_function
    from rrarm.model.native import native

    repeats = args.repeats
    calls = args.calls or (200_000 if args.quick else 1_000_000)
    arm = rrarm.RRArm()
    p = arm.p
    fn = native()
    rng = np.random.default_rng(0)
    q, qd, u, a = (rng.uniform(-2, 2, 2) for _ in range(4))
    tau = arm.inverse_dynamics(q, qd, a)
    Q, QD, U, A = (rng.uniform(-2, 2, (BATCH_N, 2)) for _ in range(4))

    # Arguments of each quantity: (q, qd, tau | qdd | qrd, qrdd) as in the generated functions.
    state_args = {"H": (q,), "C": (q, qd), "G": (q,), "Y": (q, qd, u, a),
                  "forward_dynamics": (q, qd, tau), "inverse_dynamics": (q, qd, a)}
    batch_args = {"H": (Q,), "C": (Q, QD), "G": (Q,), "Y": (Q, QD, U, A),
                  "forward_dynamics": (Q, QD, U), "inverse_dynamics": (Q, QD, A)}
    # The generated functions all take p (Y ignores it for eq. 22's theta); the lambdified Y does not.
    takes_p = {k: True for k in QUANTITIES}

    notes: list[str] = []
    cand: list[Candidate] = []
    lam = lambdified()
    casadi = {k: load_function(k) for k in QUANTITIES}
    for k in QUANTITIES:
        sa = state_args[k]
        pa = (p,) if takes_p[k] else ()
        cand += [Candidate(f"rrarm:{k}", getattr(arm, k), sa),
                 Candidate(f"batch:{k}", getattr(arm, k + "_batch"), batch_args[k], per=BATCH_N),
                 Candidate(f"casadi:{k}", casadi[k], sa + pa),
                 Candidate(f"lambdify:{k}", lam[k], sa + (pa if k != "Y" else ()))]

    try:
        import pinocchio as pin
        model = pinocchio_model(p)
        data = model.createData()
        pin_args = {"H": (model, data, q), "C": (model, data, q, qd), "G": (model, data, q),
                    "Y": (model, data, q, qd, a), "forward_dynamics": (model, data, q, qd, tau),
                    "inverse_dynamics": (model, data, q, qd, a)}
        for k in QUANTITIES:
            cand.append(Candidate(f"pin:{k}", getattr(pin, PIN_NAMES[k]), pin_args[k]))
    except ImportError:
        pin = None
        notes.append("Pinocchio (pin) is not installed: its columns are empty.")

    # Where arm.H(q)'s time goes (timed in the same interleaved run).
    overhead = [Candidate("ovh:arm.H(q)", arm.H, (q,)),
                Candidate("ovh:native.H(q, p)", fn.H, (q, p)),
                Candidate("ovh:np.empty((2, 2))", np.empty, ((2, 2),)),
                Candidate("ovh:len(q)", len, (q,))]
    if pin is not None:
        overhead.append(Candidate("ovh:pin.crba", pin.crba, pin_args["H"]))

    # Agreement at the test state (reported, never asserted).
    agree = _agreement(arm, lam, casadi, p, q, qd, u, a, tau, pin, model if pin else None, data if pin else None)

    # Compiled loops first (separate processes, alternated), then the Python calls (interleaved).
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-") as tmp:
        c_exe, c_info = build_c_loop(Path(tmp))
        pin_exe, pin_info = build_pinocchio_loop(args.pinocchio_cpp) if pin is not None else (None, "pin is not installed")
        exes = {k: e for k, e in (("c", c_exe), ("pin", pin_exe)) if e is not None}
        loops, checks = time_loops(exes, calls, repeats) if exes else ({}, {})
    t = time_calls(cand + overhead, repeats)

    c_ns = loops.get("c", {})
    pc_ns = loops.get("pin", {})
    rows = []
    for k in QUANTITIES:
        pin_py = t.get(f"pin:{k}")
        pin_ref = pc_ns.get(k) if pc_ns else pin_py
        rows.append([k + ("\\*" if k == "Y" else ""), fmt_ns(c_ns.get(k)), fmt_ns(t[f"rrarm:{k}"]), fmt_ns(t[f"batch:{k}"]),
                     fmt_ns(t[f"casadi:{k}"]), fmt_ns(t[f"lambdify:{k}"]), fmt_ns(pin_py), fmt_ns(pc_ns.get(k)),
                     fmt_ratio(c_ns.get(k), pin_ref), fmt_ratio(t[f"rrarm:{k}"], pin_py), fmt_ratio(t[f"casadi:{k}"], t[f"rrarm:{k}"])])
    c_vs = "C / pin C++" if pc_ns else "C / pin Py"
    header = ["quantity", "C loop ns", "rrarm Python ns", f"rrarm batch ns/state (N={BATCH_N})", "CasADi call ns",
              "lambdify ns", "Pinocchio Python ns", "Pinocchio C++ ns", c_vs, "rrarm / pin Py", "CasADi / rrarm"]
    notes_main = [
        f"Median of {repeats} repetitions.  C loops: {calls:,} calls per repetition over 65536 varying states "
        "(fewer, e.g. 1024 cycled, let the branch predictor learn libm's sin/cos paths and halve the time), "
        "the two loop binaries run alternately.  Python: one fixed state per call, timeit loops of ~20 ms, all "
        f"candidates interleaved (the ~10 ns of the timeit loop are included); batch: {BATCH_N} random states.",
        f"C loop: `{c_info}` over generated/rr/rrarm_rr_dynamics.c as its own translation unit (real calls, no LTO)."
        if c_exe else f"C loop: not run ({c_info}).",
        f"Pinocchio C++: {pin_info}." if pin_exe else f"Pinocchio C++: not run ({pin_info}); the C column is compared with Pinocchio's Python calls.",
        "Pinocchio: " + ", ".join(f"{k} = `pin.{v}`" for k, v in PIN_NAMES.items()) + ". `crba` fills the upper "
        "triangle only; the C++ loop copies it to the lower one (rrarm_H returns the full matrix), pin's Python `crba` returns it as is.",
        "\\*Y: rrarm's Y(q, qd, qrd, qrdd) is (2, 9) over paper eq. 22's theta; Pinocchio's "
        "`computeJointTorqueRegressor(q, v, a)` is (2, 20) over 10 inertial parameters per body and has no separate "
        "reference velocity (qrd = qd): a different parametrisation of the same torque, not the same output.",
        "lambdify forward_dynamics = lambdified H, C, D, G + `np.linalg.solve` (composed as a user would); "
        "the others are single lambdified matrices.  CasADi call = `rrarm.model.generated.load_function(k)(q, ..., p)` "
        "(generic path: numpy -> DM conversion of each argument, DM result).",
    ]
    if checks.get("c") and checks.get("pin"):
        compared = [k for k in QUANTITIES if k != "Y"]
        differ = [k for k in compared if not _close(checks["c"][k], checks["pin"][k])]
        notes_main.append("The C and Pinocchio C++ loops' checksums (sum of every output over all calls) "
                          + (f"agree to 1e-9 for all of {', '.join(compared)}: same quantities, same states." if not differ
                             else f"DIFFER for {', '.join(differ)} (agree for the others of {', '.join(compared)})."))
    notes_main.append(agree)
    yield Section("Dynamics, ns per call (RR arm, paper defaults)", markdown_table(header, rows), notes_main)

    # Targets of the issue.
    trows = []
    for k in QUANTITIES:
        ref, ref_name = (pc_ns.get(k), f"Pinocchio C++ {PIN_NAMES[k]}") if pc_ns else (t.get(f"pin:{k}"), f"pin.{PIN_NAMES[k]} (Python)")
        if c_ns.get(k) is None or ref is None:
            ok = None
        else:
            ok = c_ns[k] <= ref
        label = f"generated C {k} <= {ref_name}" + (" (different output, see \\*)" if k == "Y" else "")
        trows.append([label, f"{fmt_ns(c_ns.get(k))} vs {fmt_ns(ref)} ns", met(ok)])
    for k in ("H", "forward_dynamics"):
        pin_py = t.get(f"pin:{k}")
        trows.append([f"arm.{k} from Python <= pin.{PIN_NAMES[k]} from Python",
                      f"{fmt_ns(t[f'rrarm:{k}'])} vs {fmt_ns(pin_py)} ns",
                      met(None if pin_py is None else t[f"rrarm:{k}"] <= pin_py)])
    for k in QUANTITIES:
        trows.append([f"arm.{k}_batch <= {BATCH_TARGET_NS:g} ns per state", f"{fmt_ns(t[f'batch:{k}'])} ns",
                      met(t[f"batch:{k}"] <= BATCH_TARGET_NS)])
    yield Section("Targets (issue)", markdown_table(["target", "measured", "status"], trows, "lrl"))

    # Overhead breakdown of one Python call.
    orows = [["rrarm_H in the C loop", fmt_ns(c_ns.get("H")), "the generated code alone"],
             ["native.H(q, p)", fmt_ns(t["ovh:native.H(q, p)"]),
              "extension call: 2 x PyArray_FROMANY + shape/NaN checks, output allocation, column- to row-major copy"],
             ["arm.H(q)", fmt_ns(t["ovh:arm.H(q)"]), "+ the Python method (attribute look-ups self._fn.H, self._p, one more call)"],
             ["np.empty((2, 2))", fmt_ns(t["ovh:np.empty((2, 2))"]), "allocating a small numpy array alone"],
             ["len(q)", fmt_ns(t["ovh:len(q)"]), "floor: a builtin call in the timeit loop"]]
    if pin is not None:
        orows.append(["pin.crba(model, data, q)", fmt_ns(t["ovh:pin.crba"]),
                      f"Pinocchio from Python (its C++ loop: {fmt_ns(pc_ns.get('H'))} ns)"])
    yield Section("Where the Python call to H goes", markdown_table(["call", "ns", "what it adds"], orows, "lrl"))


def _close(a: float, b: float, rtol: float = 1e-9) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1.0)


def _agreement(arm, lam, casadi, p, q, qd, u, a, tau, pin, model, data) -> str:
    """One sentence: the largest difference of every candidate from rrarm at the test state."""
    ref = {"H": arm.H(q), "C": arm.C(q, qd), "G": arm.G(q), "Y": arm.Y(q, qd, u, a),
           "forward_dynamics": arm.forward_dynamics(q, qd, tau), "inverse_dynamics": arm.inverse_dynamics(q, qd, a)}
    args = {"H": (q,), "C": (q, qd), "G": (q,), "Y": (q, qd, u, a), "forward_dynamics": (q, qd, tau),
            "inverse_dynamics": (q, qd, a)}
    worst = {"CasADi": 0.0, "lambdify": 0.0}
    for k, r in ref.items():
        extra = () if k == "Y" else (p,)
        worst["CasADi"] = max(worst["CasADi"], float(np.max(np.abs(np.array(casadi[k](*args[k], p)).reshape(r.shape) - r))))
        worst["lambdify"] = max(worst["lambdify"], float(np.max(np.abs(np.asarray(lam[k](*args[k], *extra), float).reshape(r.shape) - r))))
    y_check = float(np.max(np.abs(arm.Y(q, qd, qd, a) @ arm.theta - arm.inverse_dynamics(q, qd, a))))
    text = (f"Agreement with rrarm at a random state (max abs difference): CasADi {worst['CasADi']:.1e}, "
            f"lambdify {worst['lambdify']:.1e}")
    if pin is not None:
        pin_out = {"H": np.triu(pin.crba(model, data, q)) + np.triu(pin.crba(model, data, q), 1).T,
                   "C": pin.computeCoriolisMatrix(model, data, q, qd), "G": pin.computeGeneralizedGravity(model, data, q),
                   "forward_dynamics": pin.aba(model, data, q, qd, tau), "inverse_dynamics": pin.rnea(model, data, q, qd, a)}
        worst_pin = max(float(np.max(np.abs(np.asarray(v) - ref[k]))) for k, v in pin_out.items())
        pi = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])
        pin_y = float(np.max(np.abs(pin.computeJointTorqueRegressor(model, data, q, qd, a) @ pi - ref["inverse_dynamics"])))
        text += (f", Pinocchio {worst_pin:.1e} (H, C, G, forward and inverse dynamics); "
                 f"|Y(q, qd, qd, qdd) theta - tau| = {y_check:.1e} for rrarm, |Y_pin pi - tau| = {pin_y:.1e} for Pinocchio.")
    else:
        text += f"; |Y(q, qd, qd, qdd) theta - tau| = {y_check:.1e}."
    return text
