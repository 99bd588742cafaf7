"""Spatial robots: derive time and C size (elbow3, puma560), PUMA 560 per call against Pinocchio.

Per call: the generated C and its Python binding against Pinocchio C++ and Python on the 6-DOF PUMA 560.

- derive: SpatialDerivation + write_robot into a temporary folder (SX graphs, base parameters,
  lemmas, serialization, C generation), median of the repetitions; C size: <prefix>dynamics.c;
  gcc -O3 -shared of it once (what the first Robot.load pays, then cached);
- rrarm C: a loop (written here) over the robot's generated C, gcc -O3, over the 65536 states of
  bench/c/states.h; Pinocchio C++: the same states, the robot as a pin::Model (joint placements
  B_{i-1} A_i and inertias B_i . I_i from the manifest's transforms), linked against
  libpinocchio_default, built once and cached;
- rrarm Python: ``robot.H(q)`` etc.; Pinocchio Python: ``pin.crba`` etc. on the same model.
"""
from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ._common import BENCH_DIR, ROOT, Candidate, Section, cache_dir, digest, fmt_ns, fmt_ratio, markdown_table, time_calls
from .dynamics import _eigen_include, _pin_prefix, time_loops

ORDER = 13
ROBOTS = ("elbow3", "puma560")
QUANTITIES = ("H", "forward_dynamics", "inverse_dynamics", "Y")
PIN_NAMES = {"H": "crba", "forward_dynamics": "aba", "inverse_dynamics": "rnea", "Y": "computeJointTorqueRegressor"}

C_LOOP = r"""
#include "states.h"
#include "timing.h"
#include HEADER
#include "params.h"
#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(name) CAT(PREFIX, name)
int main(int argc, char** argv) {
  long calls = atol(argv[1]); int repeats = atoi(argv[2]);
  make_states();
  static casadi_real out[NDOF * 11 * NDOF + 8], w[16384];
  static casadi_int iw[1024];
  casadi_real* res[1] = {out};
  TIME_LOOP("H", { const casadi_real* arg[2] = {st->q, P}; FN(H)(arg, res, iw, w, 0);
                   for (int i = 0; i < NDOF * NDOF; ++i) sum += out[i]; });
  TIME_LOOP("Y", { const casadi_real* arg[5] = {st->q, st->qd, st->qd, st->a, P}; FN(Y)(arg, res, iw, w, 0);
                   for (int i = 0; i < NDOF * 10 * NDOF; ++i) sum += out[i]; });
  TIME_LOOP("forward_dynamics", { const casadi_real* arg[4] = {st->q, st->qd, st->u, P};
                   FN(forward_dynamics)(arg, res, iw, w, 0); for (int i = 0; i < NDOF; ++i) sum += out[i]; });
  TIME_LOOP("inverse_dynamics", { const casadi_real* arg[4] = {st->q, st->qd, st->a, P};
                   FN(inverse_dynamics)(arg, res, iw, w, 0); for (int i = 0; i < NDOF; ++i) sum += out[i]; });
  return 0;
}
"""

CPP_LOOP = r"""
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include "states.h"
#include "timing.h"
#include "model.h"
int main(int argc, char** argv) {
  using namespace pinocchio;
  long calls = atol(argv[1]); int repeats = atoi(argv[2]);
  make_states();
  Model model;
  JointIndex parent = 0;
  for (int i = 0; i < NDOF; ++i) {
    Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(PLACE_R[i]);
    SE3 place(R, Eigen::Vector3d(PLACE_P[i][0], PLACE_P[i][1], PLACE_P[i][2]));
    JointIndex j = PRISMATIC[i] ? model.addJoint(parent, JointModelPZ(), place, "j" + std::to_string(i))
                                : model.addJoint(parent, JointModelRZ(), place, "j" + std::to_string(i));
    Eigen::Matrix3d I = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(INERTIA[i]);
    model.appendBodyToJoint(j, Inertia(MASS[i], Eigen::Vector3d(COM[i][0], COM[i][1], COM[i][2]), I), SE3::Identity());
    parent = j;
  }
  model.gravity.linear(Eigen::Vector3d(GRAVITY[0], GRAVITY[1], GRAVITY[2]));
  Data data(model);
  Eigen::VectorXd tau(NDOF);
  typedef Eigen::Map<const Eigen::VectorXd> Map;
  TIME_LOOP("H", { crba(model, data, Map(st->q, NDOF));
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    sum += data.M.sum(); });
  TIME_LOOP("Y", { computeJointTorqueRegressor(model, data, Map(st->q, NDOF), Map(st->qd, NDOF), Map(st->a, NDOF));
    sum += data.jointTorqueRegressor.sum(); });
  TIME_LOOP("forward_dynamics", {
    tau = Map(st->u, NDOF) - DAMPING.cwiseProduct(Map(st->qd, NDOF));
    aba(model, data, Map(st->q, NDOF), Map(st->qd, NDOF), tau); sum += data.ddq.sum(); });
  TIME_LOOP("inverse_dynamics", { rnea(model, data, Map(st->q, NDOF), Map(st->qd, NDOF), Map(st->a, NDOF));
    sum += (data.tau + DAMPING.cwiseProduct(Map(st->qd, NDOF))).sum(); });
  return 0;
}
"""


def pinocchio_model(robot):
    """The robot as a pin.Model from its manifest's transforms (T_i = A_i M(q_i) B_i)."""
    import pinocchio as pin
    joints, pr = robot.manifest["spatial"]["joints"], robot.parameters
    model, parent, prev_B = pin.Model(), 0, np.eye(4)
    for i, j in enumerate(joints, start=1):
        if not np.allclose(j["axis"], [0, 0, 1]):
            raise ValueError(f"{robot.name}: joint {i} is not about/along z (the benchmark's pin model assumes DH)")
        place = prev_B @ np.array(j["A"])
        jm = pin.JointModelPZ() if j["type"] == "prismatic" else pin.JointModelRZ()
        jid = model.addJoint(parent, jm, pin.SE3(place[:3, :3], place[:3, 3]), f"j{i}")
        I = np.empty((3, 3))
        for k, (a, b) in zip(("xx", "xy", "xz", "yy", "yz", "zz"), ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            I[a, b] = I[b, a] = pr[f"I{k}{i}"]
        B = np.array(j["B"])
        inertia = pin.SE3(B[:3, :3], B[:3, 3]).act(pin.Inertia(pr[f"m{i}"], np.array([pr[f"c{a}{i}"] for a in "xyz"]), I))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent, prev_B = jid, B
    model.gravity.linear = np.array(robot.manifest["spatial"]["gravity"])
    return model


def _array(values) -> str:
    return "{" + ", ".join(f"{float(v):.17g}" for v in values) + "}"


def model_header(robot, model) -> str:
    n = robot.n
    damping = ", ".join(f"{robot.parameters['d' + str(i)]:.17g}" for i in range(1, n + 1))
    rows = [f"#define NJ {n}",
            f"static const double PLACE_R[{n}][9] = {{{', '.join(_array(model.jointPlacements[i].rotation.ravel()) for i in range(1, n + 1))}}};",
            f"static const double PLACE_P[{n}][3] = {{{', '.join(_array(model.jointPlacements[i].translation) for i in range(1, n + 1))}}};",
            f"static const double MASS[{n}] = {_array(model.inertias[i].mass for i in range(1, n + 1))};",
            f"static const double COM[{n}][3] = {{{', '.join(_array(model.inertias[i].lever) for i in range(1, n + 1))}}};",
            f"static const double INERTIA[{n}][9] = {{{', '.join(_array(model.inertias[i].inertia.ravel()) for i in range(1, n + 1))}}};",
            f"static const int PRISMATIC[{n}] = {{{', '.join('1' if t == 'prismatic' else '0' for t in robot.joint_types)}}};",
            f"static const double GRAVITY[3] = {_array(model.gravity.linear)};",
            f"static const Eigen::VectorXd DAMPING = (Eigen::VectorXd({n}) << {damping}).finished();"]
    return "\n".join(rows) + "\n"


def build_loops(robot, model, tmp: Path) -> tuple[dict, list[str]]:
    n, prefix, folder = robot.n, robot.manifest["prefix"], robot.folder
    exes, notes = {}, []
    (tmp / "c_loop.c").write_text(C_LOOP)
    (tmp / "params.h").write_text(f"static const double P[] = {_array(robot.p)};\n")
    cc = os.environ.get("CC") or "gcc"
    exe = tmp / "c_loop"
    cmd = [cc, "-O3", "-std=c99", "-D_POSIX_C_SOURCE=199309L", f"-DNDOF={n}", f"-DPREFIX={prefix}",
           f'-DHEADER="{prefix}dynamics.h"', f"-I{tmp}", f"-I{BENCH_DIR / 'c'}", f"-I{folder}",
           str(tmp / "c_loop.c"), str(folder / f"{prefix}dynamics.c"), "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode == 0:
        exes["c"] = exe
    else:
        notes.append(f"C loop: build failed ({proc.stderr.strip().splitlines()[-1:]})")
    prefix_pin = _pin_prefix()
    cxx = os.environ.get("CXX") or "g++"
    if prefix_pin is None or not shutil.which(cxx):
        return exes, notes + ["Pinocchio C++ loop: no headers or compiler"]
    header = model_header(robot, model)
    flags = ["-O3", "-DNDEBUG", "-std=c++17", "-w", f"-DNDOF={n}", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
             "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
             "-DBOOST_FUSION_INVOKE_MAX_ARITY=12", "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
             f"-I{BENCH_DIR / 'c'}", f"-I{prefix_pin / 'include'}", f"-I{_eigen_include(prefix_pin)}"]
    libs = [f"-L{prefix_pin / 'lib'}", f"-Wl,-rpath,{prefix_pin / 'lib'}", "-lpinocchio_default"]
    import pinocchio
    out = cache_dir(f"pinocchio-spatial-{digest(CPP_LOOP, header, ' '.join(flags + libs), pinocchio.__version__)}") / "loop"
    if not out.is_file():
        print("(building the Pinocchio C++ loop for the spatial robot: about 30 s, once)", file=sys.stderr, flush=True)
        src = out.parent / "loop.cpp"
        src.write_text(CPP_LOOP)
        (out.parent / "model.h").write_text(header)
        tmp_exe = out.with_name(f"loop.tmp{os.getpid()}")
        proc = subprocess.run([cxx, *flags, f"-I{out.parent}", str(src), "-o", str(tmp_exe), *libs],
                              capture_output=True, text=True)
        if proc.returncode == 0:
            os.replace(tmp_exe, out)
        else:
            notes.append(f"Pinocchio C++ loop: build failed ({proc.stderr.strip().splitlines()[-1:]})")
    if out.is_file():
        exes["pin"] = out
    return exes, notes


def derive_rows(repeats: int) -> list[list]:
    """Derivation time (median), generated C size, gcc -O3 time of the shared library."""
    sys.path.insert(0, str(ROOT))
    from derive.description import load_description
    from derive.write import write_robot
    rows = []
    for name in ROBOTS:
        path = ROOT / "robots" / f"{name}.yaml"
        times = []
        with tempfile.TemporaryDirectory(prefix="rrarm-bench-spatial-") as tmp:
            for _ in range(repeats):
                t0 = time.perf_counter()
                write_robot(load_description(path), path.read_bytes(), Path(tmp) / name)
                times.append(time.perf_counter() - t0)
            c_file = Path(tmp) / name / f"rrarm_{name}_dynamics.c"
            size = c_file.stat().st_size
            t0 = time.perf_counter()
            subprocess.run([os.environ.get("CC") or "gcc", "-O3", "-fPIC", "-shared", str(c_file), "-o",
                            str(Path(tmp) / "lib.so"), "-lm"], check=True, capture_output=True)
            t_cc = time.perf_counter() - t0
        rows.append([name, f"{statistics.median(times):.2f} s", f"{size / 1e6:.2f} MB", f"{t_cc:.1f} s"])
    return rows


def run(args):
    from rrarm.model.robot import Robot
    import pinocchio as pin
    repeats = args.repeats
    yield Section("Spatial robots: derivation and generated C",
                  markdown_table(["robot", "derive (median)", "dynamics.c", "gcc -O3 -shared"],
                                 derive_rows(min(repeats, 3)), "lrrr"),
                  ["derive: load the description, build the SX graphs, base parameters, lemmas, write the folder; "
                   "the gcc time is paid once by the first Robot.load (then cached)."])
    calls = getattr(args, "calls", None) or (100_000 if args.quick else 500_000)
    robot = Robot.load("puma560")
    model = pinocchio_model(robot)
    data = model.createData()
    n = robot.n
    rng = np.random.default_rng(1)
    q, qd, u, a = (rng.uniform(-2, 2, n) for _ in range(4))
    D = robot.D
    cand = [Candidate("py:H", robot.H, (q,)), Candidate("py:forward_dynamics", robot.forward_dynamics, (q, qd, u)),
            Candidate("py:inverse_dynamics", robot.inverse_dynamics, (q, qd, a)), Candidate("py:Y", robot.Y, (q, qd, qd, a)),
            Candidate("pin:H", pin.crba, (model, data, q)), Candidate("pin:forward_dynamics", pin.aba, (model, data, q, qd, u - D @ qd)),
            Candidate("pin:inverse_dynamics", pin.rnea, (model, data, q, qd, a)),
            Candidate("pin:Y", pin.computeJointTorqueRegressor, (model, data, q, qd, a))]
    err = float(np.abs(pin.rnea(model, data, q, qd, a) + D @ qd - robot.inverse_dynamics(q, qd, a)).max())
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-spatial-") as tmp:
        exes, notes = build_loops(robot, model, Path(tmp))
        loops, checks = time_loops(exes, calls, repeats)
    t = time_calls(cand, repeats)
    rows = []
    for k in QUANTITIES:
        c_ns, pc_ns = loops.get("c", {}).get(k), loops.get("pin", {}).get(k)
        rows.append([k + ("\\*" if k == "Y" else ""), fmt_ns(c_ns), fmt_ns(pc_ns), fmt_ratio(c_ns, pc_ns),
                     fmt_ns(t[f"py:{k}"]), fmt_ns(t[f"pin:{k}"]), fmt_ratio(t[f"py:{k}"], t[f"pin:{k}"])])
    if checks.get("c") and checks.get("pin"):
        same = [k for k in ("H", "forward_dynamics", "inverse_dynamics")
                if abs(checks["c"][k] - checks["pin"][k]) <= 1e-9 * max(1.0, abs(checks["c"][k]))]
        notes.append(f"C and Pinocchio C++ checksums (sums of every output over the same states and parameters) "
                     f"agree to 1e-9 for {len(same)} of 3: {', '.join(same) or 'none'}.")
    notes = [f"Median of {repeats} repetitions; C loops {calls:,} calls over 65536 states, the two binaries "
             "alternately; Python calls interleaved (timeit loops of ~20 ms).",
             f"|rnea + D qd - inverse_dynamics| = {err:.1e} at the timed state.",
             "\\*Y: rrarm's (6, 60) Y(q, qd, qd, qdd) in the standard parameters of the link frames (the "
             "Christoffel form); Pinocchio's (6, 60) computeJointTorqueRegressor(q, v, a) in the joint frames.", *notes]
    header = ["PUMA 560", "rrarm C ns", "Pinocchio C++ ns", "C / pin C++", "rrarm Python ns", "Pinocchio Python ns",
              "rrarm / pin Py"]
    yield Section("PUMA 560 dynamics per call", markdown_table(header, rows, "l" + "r" * 6), notes)
