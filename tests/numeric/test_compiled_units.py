"""A robot's functions compiled one unit per function, on first need (rrarm.model.csplit,
rrarm.model.compiled, rrarm.model.native), and called from closed loops (rrarm.model.symbolic).

    every shipped robot's dynamics.c             one unit per manifest function, nothing else
    a unit's compiled code                       = CasADi's own evaluation of the serialized Function
    two units linked together                    need their own prefixes (broken variant: without)
    a file whose blocks call each other          refused (UnitError): compiled whole
    Robot.load(...).H(q) in a fresh cache         compiles H (and its batch twin), nothing else
    a PUMA 560 closed loop                        calls the compiled Y and forward dynamics (its C
                                                  declares them) and equals the inlined loop
    a build of 64 kB of C or more                 one line on stderr saying what and why; none
                                                  for a small or a cached build
Private caches (XDG_CACHE_HOME under tmp_path) where the test counts what was compiled.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rrarm.model import ccompile, compiled, symbolic
from rrarm.model.csplit import UnitError, split_units
from rrarm.model.generated import load_function, manifest, robot_folder, shipped_robots

ROOT = Path(__file__).resolve().parents[2]


def dynamics_c(robot: str) -> str:
    info = manifest(robot)
    return (robot_folder(robot) / f"{info['prefix']}dynamics.c").read_text()


@pytest.mark.parametrize("robot", shipped_robots())
def test_every_function_gets_a_unit_of_its_own(robot):
    units = split_units(dynamics_c(robot))
    assert set(units) == set(manifest(robot)["functions"])
    for name, text in units.items():
        assert text.count("\nstatic int casadi_f") == 1, name
        assert f"CASADI_SYMBOL_EXPORT int {name}(" in text
        others = [n for n in units if n != name and f"CASADI_SYMBOL_EXPORT int {n}(" in text]
        assert others == [], f"the unit of {name} defines {others} too"


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache" / "rrarm"


@pytest.mark.parametrize("robot, names", [("rr", ["H", "H_sc", "Y", "forward_dynamics"]),
                                          ("elbow3", ["C", "Y", "forward_dynamics", "pose"])])
def test_a_units_code_equals_casadis_evaluation(private_cache, robot, names):
    rng = np.random.default_rng(7)
    libs = compiled.libraries(robot, names)
    for full, lib in libs.items():
        reference, code = load_function(full, robot), ca.external(full, str(lib))
        for _ in range(3):
            args = [rng.uniform(-2, 2, reference.sparsity_in(i).shape) for i in range(reference.n_in())]
            args[-1] = np.abs(args[-1]) + 0.1 if reference.name_in(reference.n_in() - 1) == "p" else args[-1]
            np.testing.assert_allclose(np.array(code(*args)), np.array(reference(*args)), rtol=1e-13, atol=1e-13,
                                       err_msg=full)
    # one unit per function: a library each, in folders named by the unit's key
    assert len({lib.parent for lib in libs.values()}) == len(names)


def test_units_need_their_own_prefixes(tmp_path):
    """Broken variant: without the per-unit prefix, two units define the same helpers and do not
    link into one library (each is a whole CasADi file)."""
    units = split_units(dynamics_c("rr"))
    a, b = units["rrarm_rr_H"], units["rrarm_rr_G"]
    plain = [t.split("\n", 1 + t.count("\n#define ", 0, t.index("/* How to prefix")))[-1] for t in (a, b)]
    assert "#define CODEGEN_PREFIX" in a and "#define CODEGEN_PREFIX" not in plain[0]
    for k, text in enumerate(plain):
        (tmp_path / f"u{k}.c").write_text(text)
    for k, text in enumerate((a, b)):
        (tmp_path / f"p{k}.c").write_text(text)
    cc = ccompile.compiler()
    bad = subprocess.run([cc, "-O0", "-fPIC", "-shared", "u0.c", "u1.c", "-o", "bad.so", "-lm"], cwd=tmp_path,
                         capture_output=True, text=True)
    good = subprocess.run([cc, "-O0", "-fPIC", "-shared", "p0.c", "p1.c", "-o", "good.so", "-lm"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert bad.returncode != 0 and "multiple definition" in bad.stderr, bad.stderr
    assert good.returncode == 0, good.stderr


def test_a_file_whose_blocks_call_each_other_is_not_split():
    text = dynamics_c("rr")
    units = split_units(text)
    body = units["rrarm_rr_H"]
    f_h = body[body.index("static int casadi_f") + len("static int "):].split("(", 1)[0]
    start = text.index("/* rrarm_rr_G:(")                 # G's body now ends by calling H's
    end = text.index("  return 0;\n}\n", start)
    calling = text[:end] + f"  return {f_h}(arg, res, iw, w, mem);\n}}\n" + text[end + len("  return 0;\n}\n"):]
    with pytest.raises(UnitError, match="calls"):
        split_units(calling)
    with pytest.raises(UnitError):
        split_units(text[: len(text) // 2])          # cut: no closing extern "C"


PROBE = r"""
import json, sys, numpy as np, rrarm
from rrarm.model.native import SerializedFunctions
robot, q = rrarm.Robot.load("puma560"), np.linspace(-1.0, 1.0, 6)
out = {"H": robot.H(q).tolist(), "H_batch": robot.H_batch(np.array([q, -q])).tolist()}
import os
def units():
    root = os.path.join(os.environ["XDG_CACHE_HOME"], "rrarm", "function_lib")
    return sorted(f for k in os.listdir(root) for f in os.listdir(os.path.join(root, k)) if f.endswith(".so"))
out["after_H"] = units()
out["fk"] = robot.fk(q).tolist()
out["after_fk"] = units()
ref = SerializedFunctions("puma560")
out["H_ref"], out["fk_ref"] = ref.H(q, robot.p).tolist(), ref.fk(q, robot.p).tolist()
print(json.dumps(out))
"""


def test_a_robot_compiles_the_functions_it_is_asked_for(tmp_path):
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    env.pop("RRARM_NO_COMPILE", None)
    proc = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, cwd=tmp_path,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["after_H"] == ["librrarm_puma560_H.so"]          # the PUMA 560 has no trig-free twins
    assert out["after_fk"] == ["librrarm_puma560_H.so", "librrarm_puma560_fk.so"]
    np.testing.assert_allclose(out["H"], out["H_ref"], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(out["H_batch"][0], out["H_ref"], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(out["fk"], out["fk_ref"], rtol=1e-14, atol=1e-15)


def test_planar_functions_inline_and_spatial_dynamics_are_calls():
    rr, puma = symbolic.functions("rr"), symbolic.functions("puma560")
    assert not any(rr.is_call(n) for n in ("H", "Y", "forward_dynamics", "inverse_dynamics"))
    assert all(puma.is_call(n) for n in ("Y", "forward_dynamics", "C"))
    assert not puma.is_call("fk")


def puma_loop():
    import rrarm
    from rrarm.sim.simulate import closed_loop
    scenario = rrarm.load_scenario(ROOT / "scenarios" / "puma560_adaptive.yaml")
    plant, reference = scenario.build_plant(), scenario.reference.build()
    controller = scenario.build_controllers()["adaptive"]
    # 4 RK4 steps: 2 samples of 2 steps, in one chunk
    return closed_loop(plant, controller, reference, t_final=0.004, dt=0.001, output_dt=0.002)


def test_a_spatial_loop_calls_the_compiled_dynamics_and_equals_the_inlined_loop(monkeypatch):
    from rrarm.sim import loop_cache
    from rrarm.sim.closed_loop import buffered
    loop = puma_loop()
    fns = loop.compiled()
    source = (loop_cache.library(loop).parent / "rrarm_closed_loop.c").read_text()
    declared = source[source.index("/* External functions */"):].split("\n\n", 1)[0]
    assert "int rrarm_puma560_Y(" in declared and "int rrarm_puma560_forward_dynamics(" in declared
    z, w = np.ascontiguousarray(loop.initial()), np.ascontiguousarray(loop.w)
    Z = np.empty((loop.samples_per_chunk, loop.nz))
    S = np.empty((loop.samples_per_chunk, sum(n for _, n in loop.signal_layout)))
    buffered(fns.chunk)(z, w, Z, S)
    # the same loop with every function inlined (no compiler: the uncompiled path), on CasADi's VM
    monkeypatch.setenv(symbolic.NO_COMPILE_ENV, "1")
    symbolic.functions.cache_clear()
    try:
        inlined = puma_loop()
        assert not symbolic.functions("puma560").is_call("Y")
        Z_inline, S_inline = (np.array(v).T for v in inlined.functions().chunk(z, w))
    finally:
        monkeypatch.delenv(symbolic.NO_COMPILE_ENV)
        symbolic.functions.cache_clear()
    assert np.abs(Z[-1, :6]).max() > 0, "the arm did not move: the comparison would say nothing"
    np.testing.assert_allclose(Z, Z_inline, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(S, S_inline, rtol=1e-12, atol=1e-14)      # the logged signals (tau, q_d, ...)


BIG_C = "double rrarm_big(double x) { return 3.0 * x; }\n/*" + "x" * ccompile.ANNOUNCE_BYTES + "*/\n"


def test_a_long_build_says_what_it_compiles_and_why(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    build = lambda text, key: ccompile.cached_library("tiny", key, "t.so", key, written={"t.c": text},  # noqa: E731
                                                      what="a test library")
    lib = build(BIG_C, "big")
    err = capsys.readouterr().err.splitlines()
    assert err == [f"rrarm: compiling a test library (first use; cached in {ccompile.cache_root()})"], err
    build(BIG_C, "big")
    assert capsys.readouterr().err == "", "a cached library was announced"
    lib.write_bytes(lib.read_bytes()[:100])
    build(BIG_C, "big")
    assert "(the cached copy failed its check;" in capsys.readouterr().err
    build("double rrarm_small(double x) { return x; }\n", "small")
    assert capsys.readouterr().err == "", "a small build was announced"
