"""Dynamics per call for robots beyond the RR arm: planar3 (shipped) and a 6-link planar chain
(derived here), against Pinocchio from Python and in C++.

Quantities: H, forward and inverse dynamics, and Y (rrarm's standard-parameter regressor, (n, 3n);
Pinocchio's computeJointTorqueRegressor, (n, 10n): the same torque, another parametrisation).
Candidates, all in the same run:
- rrarm C: bench/c/chain_loop.c over the robot's generated C, gcc -O3, 10^6 calls over 65536 states;
- Pinocchio C++: bench/cpp/pinocchio_chain_loop.cpp, linked against libpinocchio_default (as
  bench/dynamics.py's loop), built once per n and cached under $XDG_CACHE_HOME/rrarm/bench/;
- rrarm Python: ``robot.H(q)`` etc. (the robot's compiled binding), and ``robot.H_batch(Q)`` per state;
- Pinocchio Python: ``pin.crba`` etc. on the same chain built in pin's Python API.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ._common import BENCH_DIR, ROOT, Candidate, Section, cache_dir, digest, fmt_ns, fmt_ratio, markdown_table, time_calls
from .dynamics import _eigen_include, _pin_prefix, time_loops

ORDER = 12
QUANTITIES = ("H", "forward_dynamics", "inverse_dynamics", "Y")
PIN_NAMES = {"H": "crba", "forward_dynamics": "aba", "inverse_dynamics": "rnea", "Y": "computeJointTorqueRegressor"}
BATCH_N = 10_000
CHAIN6 = """# A 6-link planar arm of uniform 0.5 m, 2 kg rods (bench/robots.py).
name: chain6
title: A 6-link planar chain (benchmark)
theta: standard
links:
""" + "".join("  - {joint: revolute, length: 0.5, mass: 2.0}\n" for _ in range(6))


def chain6_folder() -> Path:
    """The 6-link chain derived once (derive.write.write_robot, about 10 s) into the bench cache."""
    sys.path.insert(0, str(ROOT))
    key = digest(CHAIN6, *(p.read_bytes() for p in sorted((ROOT / "derive").glob("*.py"))))
    folder = cache_dir(f"chain6-{key}") / "chain6"
    if not (folder / "manifest.json").is_file():
        from derive.description import parse_description
        from derive.write import write_robot
        import yaml
        print("(deriving the 6-link chain once, about 10 s)", file=sys.stderr, flush=True)
        write_robot(parse_description(yaml.safe_load(CHAIN6), "chain6"), CHAIN6.encode(), folder)
    return folder


def pinocchio_chain(robot):
    import pinocchio as pin
    pr = robot.parameters
    model = pin.Model()
    parent, at = 0, np.zeros(3)
    for i in range(1, robot.n + 1):
        j = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), at), f"j{i}")
        model.appendBodyToJoint(j, pin.Inertia(pr[f"m{i}"], np.array([pr[f"lc{i}"], 0.0, 0.0]),
                                               np.diag([0.0, pr[f"I{i}"], pr[f"I{i}"]])), pin.SE3.Identity())
        parent, at = j, np.array([pr[f"L{i}"], 0.0, 0.0])
    model.gravity.linear = np.array([0.0, -pr["g"], 0.0])
    return model


def build_loops(robot, tmp: Path, mode: str) -> tuple[dict, list[str]]:
    """{'c': exe, 'pin': exe} for this robot (what could be built) and notes on what could not."""
    n, prefix, folder = robot.n, robot.manifest["prefix"], robot.folder
    exes, notes = {}, []
    cc = os.environ.get("CC") or "gcc"
    if shutil.which(cc):
        exe = tmp / f"chain_loop_{robot.name}"
        cmd = [cc, "-O3", "-std=c99", "-D_POSIX_C_SOURCE=199309L", f"-DNDOF={n}", f"-DPREFIX={prefix}",
               f'-DHEADER="{prefix}dynamics.h"', f"-I{BENCH_DIR / 'c'}", f"-I{folder}",
               str(BENCH_DIR / "c" / "chain_loop.c"), str(folder / f"{prefix}dynamics.c"), "-o", str(exe), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode == 0:
            exes["c"] = exe
        else:
            notes.append(f"{robot.name} C loop: build failed ({proc.stderr.strip().splitlines()[-1:]})")
    cxx = os.environ.get("CXX") or "g++"
    try:
        import pinocchio
        prefix_pin = _pin_prefix()
    except ImportError:
        pinocchio, prefix_pin = None, None
    if mode != "off" and pinocchio is not None and prefix_pin is not None and shutil.which(cxx):
        eigen = _eigen_include(prefix_pin)
        src = BENCH_DIR / "cpp" / "pinocchio_chain_loop.cpp"
        flags = ["-O3", "-DNDEBUG", "-std=c++17", "-w", f"-DNDOF={n}", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
                 "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
                 "-DBOOST_FUSION_INVOKE_MAX_ARITY=12", "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
                 f"-I{BENCH_DIR / 'c'}", f"-I{prefix_pin / 'include'}", f"-I{eigen}"]
        libs = [f"-L{prefix_pin / 'lib'}", f"-Wl,-rpath,{prefix_pin / 'lib'}", "-lpinocchio_default"]
        key = digest(src.read_bytes(), (BENCH_DIR / "c" / "chain_loop_common.h").read_bytes(),
                     (BENCH_DIR / "c" / "timing.h").read_bytes(), (BENCH_DIR / "c" / "states.h").read_bytes(),
                     " ".join(flags + libs),
                     pinocchio.__version__)
        out = cache_dir(f"pinocchio-chain-{key}") / "pinocchio_chain_loop"
        if not out.is_file():
            print(f"(building the Pinocchio C++ loop for n = {n}: about 30 s, once)", file=sys.stderr, flush=True)
            tmp_exe = out.with_name(f"{out.name}.tmp{os.getpid()}")
            proc = subprocess.run([cxx, *flags, str(src), "-o", str(tmp_exe), *libs], capture_output=True, text=True)
            if proc.returncode == 0:
                os.replace(tmp_exe, out)
            else:
                notes.append(f"{robot.name} Pinocchio C++ loop: build failed")
        if out.is_file():
            exes["pin"] = out
    return exes, notes


def run(args):
    from rrarm.model.robot import Robot

    calls = args.calls or (200_000 if args.quick else 1_000_000)
    mode = getattr(args, "pinocchio_cpp", "linked")
    rows, notes = [], []
    robots = [Robot.load("planar3"), Robot.load(chain6_folder())]
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
        notes.append("Pinocchio (pin) is not installed: its columns are empty.")
    for robot in robots:
        n = robot.n
        rng = np.random.default_rng(1)
        q, qd, u, a = (rng.uniform(-2, 2, n) for _ in range(4))
        Q, QD, U, A = (rng.uniform(-2, 2, (BATCH_N, n)) for _ in range(4))
        args_of = {"H": (q,), "forward_dynamics": (q, qd, u), "inverse_dynamics": (q, qd, a), "Y": (q, qd, u, a)}
        batch_of = {"H": (Q,), "forward_dynamics": (Q, QD, U), "inverse_dynamics": (Q, QD, A), "Y": (Q, QD, U, A)}
        cand = []
        for k in QUANTITIES:
            cand += [Candidate(f"py:{k}", getattr(robot, k), args_of[k]),
                     Candidate(f"batch:{k}", getattr(robot, k + "_batch"), batch_of[k], per=BATCH_N)]
        if pin is not None:
            model = pinocchio_chain(robot)
            data = model.createData()
            pin_args = {"H": (model, data, q), "forward_dynamics": (model, data, q, qd, u),
                        "inverse_dynamics": (model, data, q, qd, a), "Y": (model, data, q, qd, a)}
            cand += [Candidate(f"pin:{k}", getattr(pin, PIN_NAMES[k]), pin_args[k]) for k in QUANTITIES]
            err = float(np.max(np.abs(pin.rnea(model, data, q, qd, a) - robot.inverse_dynamics(q, qd, a))))
            notes.append(f"{robot.name}: |rnea - inverse_dynamics| = {err:.1e} at the timed state.")
        with tempfile.TemporaryDirectory(prefix="rrarm-bench-robots-") as tmp:
            exes, build_notes = build_loops(robot, Path(tmp), mode)
            notes += build_notes
            params = [f"{x:.17g}" for x in robot.p]
            loops, checks = time_loops_with_params(exes, calls, args.repeats, params)
        t = time_calls(cand, args.repeats)
        for k in QUANTITIES:
            c_ns, pc_ns = loops.get("c", {}).get(k), loops.get("pin", {}).get(k)
            pin_py = t.get(f"pin:{k}")
            rows.append([f"{robot.name} (n={n})", k + ("\\*" if k == "Y" else ""), fmt_ns(c_ns), fmt_ns(pc_ns),
                         fmt_ratio(c_ns, pc_ns), fmt_ns(t[f"py:{k}"]), fmt_ns(pin_py), fmt_ratio(t[f"py:{k}"], pin_py),
                         fmt_ns(t[f"batch:{k}"])])
        if checks.get("c") and checks.get("pin"):
            same = [k for k in ("H", "forward_dynamics", "inverse_dynamics")
                    if abs(checks["c"][k] - checks["pin"][k]) <= 1e-9 * max(1.0, abs(checks["c"][k]))]
            compared = ("H", "forward_dynamics", "inverse_dynamics")
            agree = ("all of " if len(same) == len(compared) else "") + (", ".join(same) or "none")
            notes.append(f"{robot.name}: the C and Pinocchio C++ checksums (sums of every output) agree to 1e-9 for "
                         f"{agree} of {', '.join(compared)}: same states, same parameters.")
    header = ["robot", "quantity", "rrarm C ns", "Pinocchio C++ ns", "C / pin C++", "rrarm Python ns",
              "Pinocchio Python ns", "rrarm / pin Py", f"rrarm batch ns/state (N={BATCH_N})"]
    notes = [f"Median of {args.repeats} repetitions; C loops {calls:,} calls over 65536 varying states, the two "
             "binaries alternately; Python calls interleaved (timeit loops of ~20 ms).",
             "\\*Y: rrarm's (n, 3n) standard-parameter regressor Y(q, qd, qrd, qrdd); Pinocchio's (n, 10n) "
             "computeJointTorqueRegressor(q, v, a): a different parametrisation of the same torque.", *notes]
    yield Section("Dynamics per call, planar3 and a 6-link planar chain", markdown_table(header, rows, "ll" + "r" * 7), notes)


def time_loops_with_params(exes: dict, calls: int, repeats: int, params: list[str]):
    """time_loops for binaries that take the parameters after CALLS REPEATS."""
    wrapped = {}
    for key, exe in exes.items():
        script = exe.with_name(exe.name + ".sh")
        script.write_text(f"#!/bin/sh\nexec {exe} \"$1\" \"$2\" {' '.join(params)}\n")
        script.chmod(0o755)
        wrapped[key] = script
    try:
        return time_loops(wrapped, calls, repeats)
    finally:
        for script in wrapped.values():
            script.unlink(missing_ok=True)
