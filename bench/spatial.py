"""Spatial robots: derive time and C size (elbow3, puma560), PUMA 560 per call and in closed loop against Pinocchio.

Per call: the generated C and its Python binding against Pinocchio C++ and Python on the 6-DOF PUMA 560;
closed loop: Slotine-Li (scenarios/puma560_adaptive.yaml) per RK4 step, rrarm's compiled path against
a C++ loop calling Pinocchio per stage.

- derive: SpatialDerivation + write_robot into a temporary folder (SX graphs, base parameters,
  lemmas, serialization, C generation), median of the repetitions; C size: <prefix>dynamics.c;
  gcc -O3 -shared of it once (what the first Robot.load pays, then cached);
- rrarm C: a loop (written here) over the robot's generated C, gcc -O3, over the 65536 states of
  bench/c/states.h; Pinocchio C++: the same states, the robot as a pin::Model (joint placements
  B_{i-1} A_i and inertias B_i . I_i from the manifest's transforms), linked against
  libpinocchio_default, built once and cached;
- rrarm Python: ``robot.H(q)`` etc.; Pinocchio Python: ``pin.crba`` etc. on the same model;
- closed loop: ``rrarm.sim.simulate.simulate(plant, controller, reference, t_final, dt)`` with a warm
  loop cache and its bare compiled chunk, against CPP_CLOSED_LOOP (classical RK4 of q, qd, theta_hat;
  per stage ``pin::computeJointTorqueRegressor`` for the law's Y and ``pin::aba`` for the plant),
  built as the per-call loop and cached; same dt, steps and stored samples.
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
#include "pin_model.h"
int main(int argc, char** argv) {
  using namespace pinocchio;
  long calls = atol(argv[1]); int repeats = atoi(argv[2]);
  make_states();
  Model model = make_model();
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

# The robot as a pin::Model from model.h (written by model_header), shared by both C++ loops.
PIN_MODEL = r"""
static pinocchio::Model make_model() {
  using namespace pinocchio;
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
  return model;
}
"""

# Slotine-Li in closed loop through Pinocchio, as one would write it in C++ (bench/c/closed_loop_hand.c's
# conventions: one timed run, a sample stored every k steps into a buffer touched before the clock).
#   ./loop STEPS STEPS_PER_SAMPLE < config
#   config: dt, K_D[n], lam[n], Gamma[10 n] (diagonals), A[n], omega[n] (q_d = A sin(omega t)),
#           x0 = q(n) qd(n) theta_hat(10 n)
# Per RK4 stage: the reference, s, qrdd; Y = computeJointTorqueRegressor(q, qd, qrdd) (Pinocchio has no
# separate reference velocity); tau = Y theta_hat - K_D s; aba(q, qd, tau - D qd); theta_hat' = -Gamma Y^T s.
CPP_CLOSED_LOOP = r"""
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <vector>
#include "model.h"
#include "pin_model.h"
#define NTH (10 * NDOF)
#define NX (2 * NDOF + NTH)
using namespace pinocchio;
typedef Eigen::VectorXd Vec;

struct Loop {
  Model model;
  Data data;
  // Every vector allocated once here: the stage function below allocates nothing.
  Vec KD = Vec::Zero(NDOF), lam = Vec::Zero(NDOF), Gamma = Vec::Zero(NTH), A = Vec::Zero(NDOF), w = Vec::Zero(NDOF);
  Vec q = Vec::Zero(NDOF), qd = Vec::Zero(NDOF), e = Vec::Zero(NDOF), ed = Vec::Zero(NDOF), s = Vec::Zero(NDOF);
  Vec qrdd = Vec::Zero(NDOF), tau = Vec::Zero(NDOF), u = Vec::Zero(NDOF), Ys = Vec::Zero(NTH);
  explicit Loop(const Model& m) : model(m), data(m) {}
};

static inline void stage(Loop& L, double t, const Vec& x, Vec& dx) {
  L.q = x.head(NDOF);
  L.qd = x.segment(NDOF, NDOF);
  for (int i = 0; i < NDOF; ++i) {
    double sn = std::sin(L.w[i] * t), cs = std::cos(L.w[i] * t);
    double ei = L.q[i] - L.A[i] * sn, edi = L.qd[i] - L.A[i] * L.w[i] * cs;
    L.e[i] = ei;
    L.ed[i] = edi;
    L.s[i] = edi + L.lam[i] * ei;
    L.qrdd[i] = -L.A[i] * L.w[i] * L.w[i] * sn - L.lam[i] * edi;
  }
  const Eigen::MatrixXd& Y = computeJointTorqueRegressor(L.model, L.data, L.q, L.qd, L.qrdd);
  L.tau.noalias() = Y * x.tail(NTH);
  L.tau -= L.KD.cwiseProduct(L.s);
  L.u = L.tau - DAMPING.cwiseProduct(L.qd);
  aba(L.model, L.data, L.q, L.qd, L.u);      // leaves data.jointTorqueRegressor (Y) alone
  L.Ys.noalias() = Y.transpose() * L.s;
  dx.head(NDOF) = L.qd;
  dx.segment(NDOF, NDOF) = L.data.ddq;
  dx.tail(NTH) = -L.Gamma.cwiseProduct(L.Ys);
}

static double now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static bool read_vec(Vec& v) {
  for (int i = 0; i < v.size(); ++i)
    if (std::scanf("%lf", &v[i]) != 1) return false;
  return true;
}

int main(int argc, char** argv) {
  if (argc < 3) { std::fprintf(stderr, "usage: %s STEPS STEPS_PER_SAMPLE < config\n", argv[0]); return 2; }
  long steps = std::atol(argv[1]), k = std::atol(argv[2]);
  if (steps < 1 || k < 1) return 2;
  Loop L(make_model());
  double h;
  Vec x(NX);
  if (std::scanf("%lf", &h) != 1 || !read_vec(L.KD) || !read_vec(L.lam) || !read_vec(L.Gamma) || !read_vec(L.A) || !read_vec(L.w) || !read_vec(x)) {
    std::fprintf(stderr, "config: expected dt, K_D, lam, Gamma, A, omega, x0\n");
    return 2;
  }
  Vec k1(NX), k2(NX), k3(NX), k4(NX), xs(NX);
  long n_samples = steps / k;
  std::vector<double> samples((size_t)(n_samples + 1) * NX, 0.0);   // zeroed: touched before the clock
  long j = 0;
  double t0 = now_ns();
  for (long n = 0; n < steps; ++n) {
    double t = (double)n * h;
    stage(L, t, x, k1);
    xs = x + (h / 2) * k1;
    stage(L, t + h / 2, xs, k2);
    xs = x + (h / 2) * k2;
    stage(L, t + h / 2, xs, k3);
    xs = x + h * k3;
    stage(L, t + h, xs, k4);
    x += (h / 6) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if ((n + 1) % k == 0) std::memcpy(&samples[(size_t)(j++) * NX], x.data(), sizeof(double) * NX);
  }
  double ns = (now_ns() - t0) / (double)steps;
  // After the clock: max |q - q_d| over the stored samples of the second half (the law tracks).
  double e_late = 0.0;
  for (long i = 0; i < j; ++i) {
    double t = (double)(i + 1) * k * h;
    if (t < 0.5 * steps * h) continue;
    for (int a = 0; a < NDOF; ++a)
      e_late = std::fmax(e_late, std::fabs(samples[(size_t)i * NX + a] - L.A[a] * std::sin(L.w[a] * t)));
  }
  std::printf("ns_per_step %.3f\n", ns);
  std::printf("max_e_late %.17g\n", e_late);
  std::printf("x");
  for (int i = 0; i < NX; ++i) std::printf(" %.17g", x[i]);
  std::printf("\n");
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
    exe, err = build_pin(robot, model, CPP_LOOP, "per-call loop")
    if exe is None:
        notes.append(f"Pinocchio C++ loop: {err}")
    else:
        exes["pin"] = exe
    return exes, notes


def build_pin(robot, model, source: str, what: str, header: str | None = None,
              pin_model: str = PIN_MODEL) -> tuple[Path | None, str]:
    """A C++ source against Pinocchio for the robot (model.h, pin_model.h beside it: by default
    model_header's and PIN_MODEL), built once per (source, model, flags, Pinocchio) and cached:
    (executable, "") or (None, why not)."""
    prefix_pin = _pin_prefix()
    cxx = os.environ.get("CXX") or "g++"
    if prefix_pin is None or not shutil.which(cxx):
        return None, "no Pinocchio headers or C++ compiler"
    header = model_header(robot, model) if header is None else header
    flags = ["-O3", "-DNDEBUG", "-std=c++17", "-w", f"-DNDOF={robot.n}", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
             "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
             "-DBOOST_FUSION_INVOKE_MAX_ARITY=12", "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
             f"-I{BENCH_DIR / 'c'}", f"-I{prefix_pin / 'include'}", f"-I{_eigen_include(prefix_pin)}"]
    libs = [f"-L{prefix_pin / 'lib'}", f"-Wl,-rpath,{prefix_pin / 'lib'}", "-lpinocchio_default"]
    import pinocchio
    # without the checkout's and environment's paths (bench/pinocchio_codegen.py::build_codegen)
    portable = [f.replace(str(BENCH_DIR), "<bench>").replace(sys.prefix, "<env>") for f in flags + libs]
    key = digest(source, pin_model, header, " ".join(portable), pinocchio.__version__)
    out = cache_dir(f"pinocchio-spatial-{key}") / "loop"
    if not out.is_file():
        print(f"(building the Pinocchio C++ {what} for {robot.name}: about 30 s, once)", file=sys.stderr, flush=True)
        src = out.parent / "loop.cpp"
        src.write_text(source)
        (out.parent / "model.h").write_text(header)
        (out.parent / "pin_model.h").write_text(pin_model)
        tmp_exe = out.with_name(f"loop.tmp{os.getpid()}")
        proc = subprocess.run([cxx, *flags, f"-I{out.parent}", str(src), "-o", str(tmp_exe), *libs],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            return None, f"build failed ({proc.stderr.strip().splitlines()[-1:]})"
        os.replace(tmp_exe, out)
    return out, ""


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
    yield closed_loop_section(args, robot, model, loops)


# -- closed loop ---------------------------------------------------------------------------------
CL_SCENARIO = "puma560_adaptive"   # its Slotine-Li controller `adaptive`, reference and plant; no payload event
CL_QUICK_T_FINAL = 10.0            # --quick: 10 000 steps instead of the scenario's 40 000


def closed_loop_case(t_final: float | None):
    """(scenario, plant, controller, reference, ClosedLoop as simulate() builds it, k, n_samples)."""
    import rrarm
    from rrarm.sim.closed_loop import ClosedLoop

    sc = rrarm.load_scenario(ROOT / "scenarios" / f"{CL_SCENARIO}.yaml")
    sim = sc.simulation
    t_final = t_final or sim.t_final
    plant, controller, reference = sc.build_plant(), sc.build_controllers()["adaptive"], sc.build_reference()
    k, n_samples = round(sim.output_dt / sim.dt), round(t_final / sim.output_dt)
    # The loop rrarm.sim.simulate.simulate builds for these arguments (same structure, so the warm
    # loop cache serves both): its bare chunk is timed apart.
    loop = ClosedLoop(plant, controller, reference, dt=sim.dt, steps_per_sample=k, samples_per_chunk=min(500, n_samples))
    return sc, plant, controller, reference, loop, k, n_samples


def pin_config(controller, reference, loop) -> tuple[str | None, str]:
    """The numbers CPP_CLOSED_LOOP reads on stdin, or (None, why not)."""
    gains = [np.asarray(g, float) for g in (controller.K_D, controller.lam, controller.Gamma)]
    if any(np.count_nonzero(g - np.diag(np.diag(g))) for g in gains):
        return None, "the C++ loop takes diagonal gains only"
    if controller.friction:
        return None, "the C++ loop has no friction parameters in theta"
    x0 = loop.initial()[: loop.nx]
    # theta_hat means other parameters in Pinocchio's regressor (the body inertias in the joint
    # frames): only theta_hat0 = 0 starts both loops from the same belief.
    if np.any(x0[2 * loop.plant.n:]):
        return None, "theta_hat0 is not zero (the two regressors' parameters differ)"
    nums = [loop.dt, *(v for g in gains for v in np.diag(g)), *reference.amplitude, *reference.omega, *x0]
    return " ".join(repr(float(v)) for v in nums), ""


def closed_loop_section(args, robot, model, loops: dict) -> Section:
    """ns per RK4 step of Slotine-Li on the PUMA 560: rrarm's compiled path against a C++ loop over Pinocchio."""
    from rrarm.sim.simulate import simulate

    from .closed_loop import chunk_loop

    repeats = args.repeats
    sc, plant, controller, reference, loop, k, n_samples = closed_loop_case(CL_QUICK_T_FINAL if args.quick else None)
    t_final, dt = n_samples * sc.simulation.output_dt, loop.dt
    steps = k * n_samples
    print("(the PUMA 560 closed loop: compiled first if the loop cache is cold, ~30 s)", file=sys.stderr, flush=True)
    fns = loop.compiled()

    def run_simulate():
        t0 = time.perf_counter()
        r = simulate(plant, controller, reference, t_final=t_final, dt=dt)
        return time.perf_counter() - t0, r

    _, r = run_simulate()                       # warm: the loop cache set up in this process
    notes = []
    exe, err = build_pin(robot, model, CPP_CLOSED_LOOP, "closed loop")
    config, why = pin_config(controller, reference, loop)
    if exe is None or config is None:
        notes.append(f"Pinocchio C++ closed loop not run: {err or why}.")
        exe = None
    S = {"simulate": [], "chunk": [], "pin": []}
    final: dict = {}
    for _ in range(repeats):
        t, r = run_simulate()
        S["simulate"].append(t / steps)
        t, done, Z = chunk_loop(fns, loop, n_samples)
        S["chunk"].append(t / done)
        final["chunk"] = Z[-1, : loop.nx]
        if exe is not None:
            out = subprocess.run([str(exe), str(steps), str(k)], input=config, capture_output=True, text=True,
                                 check=True).stdout
            ns, final["pin"] = run_binary_output(out)
            S["pin"].append(ns * 1e-9)
            final["pin_e_late"] = next(float(line.split()[1]) for line in out.splitlines() if line.startswith("max_e_late"))
    ns = {key: statistics.median(v) * 1e9 if v else None for key, v in S.items()}
    labels = {"simulate": "rrarm `simulate(plant, controller, reference, t_final, dt)`, warm loop cache",
              "chunk": "rrarm bare compiled chunk (simulate's chunk loop alone)",
              "pin": "C++ loop: `pin::aba` + `pin::computeJointTorqueRegressor` per RK4 stage"}
    rows = [[labels[key], f"{x * 1e-9 * steps:.3f}" if x else "—", fmt_ns(x), fmt_ratio(x, ns["pin"])]
            for key, x in ns.items()]

    # Sanity: both loops track (max |q - q_d| over the second half of the run), and the bare chunk is simulate's loop.
    late = r.t >= 0.5 * t_final - 1e-9
    e_rrarm = float(np.abs(r.q[late] - r.desired["q_d"][late]).max())
    x_sim = np.concatenate([r.q[-1], r.qd[-1], r.xc[-1]])
    per_call = ""
    c_calls, pin_calls = loops.get("c", {}), loops.get("pin", {})
    if all(key in c_calls and key in pin_calls for key in ("forward_dynamics", "Y")):
        c4 = 4 * (c_calls["forward_dynamics"] + c_calls["Y"])
        p4 = 4 * (pin_calls["forward_dynamics"] + pin_calls["Y"])
        per_call = (f"  The calls alone, 4 x (forward dynamics + Y) of the table above: rrarm C {c4 / 1e3:.1f} µs, "
                    f"Pinocchio C++ {p4 / 1e3:.1f} µs per step.")
    notes = [
        f"{CL_SCENARIO}.yaml's Slotine-Li controller `adaptive` (K_D per joint, lam = 5, Gamma diagonal per link, "
        f"theta_hat0 = 0) on its plant and sinusoids, no payload event; {steps:,} RK4 steps of dt = {dt * 1e3:g} ms "
        f"(t_final = {t_final:g} s), state q, qd and the 60 theta_hat (72 numbers), one sample stored every {k} steps "
        f"in every candidate.  Median of {repeats} repetitions, the three candidates in turn in each; the C++ loop "
        "by its own clock around the loop (process start excluded); '/ pin C++' the ratio of the medians."
        + (f"  --quick: t_final cut to {CL_QUICK_T_FINAL:g} s." if args.quick else ""),
        "Not the same law to the last term: rrarm's Y(q, qd, qrd, qrdd) is the Slotine-Li regressor (Y theta = "
        "H qrdd + C(q, qd) qrd + G); Pinocchio has no separate reference velocity, so the C++ loop uses "
        "computeJointTorqueRegressor(q, qd, qrdd) (H qrdd + C(q, qd) qd + G), with Pinocchio's own 60 parameters "
        "(body inertias in the joint frames).  The work per stage is of the same kind (a 6 x 60 regressor, "
        "Y theta_hat, Y^T s, forward dynamics with the viscous friction), so the cost is what is compared, not the "
        "trajectories.",
        f"Both track: max |q - q_d| over the second half rrarm {e_rrarm:.3g} rad"
        + (f", Pinocchio C++ loop {final['pin_e_late']:.3g} rad" if "pin_e_late" in final else "")
        + f"; bare chunk vs simulate() final (q, qd, theta_hat) {float(np.abs(final['chunk'] - x_sim).max()):.1e}."
        + per_call,
        *notes,
    ]
    header = [f"PUMA 560 Slotine-Li, {steps:,} RK4 steps", "s per run", "per step", "/ pin C++"]
    return Section("PUMA 560 closed loop (joint-space adaptive), per RK4 step", markdown_table(header, rows), notes)


def run_binary_output(out: str) -> tuple[float, np.ndarray]:
    """(ns per step, final x) from the C++ closed loop's output."""
    ns = x = None
    for line in out.splitlines():
        key, *vals = line.split()
        if key == "ns_per_step":
            ns = float(vals[0])
        elif key == "x":
            x = np.array([float(v) for v in vals])
    if ns is None or x is None:
        raise ValueError(f"unexpected output of the C++ closed loop: {out[:200]!r}")
    return ns, x
