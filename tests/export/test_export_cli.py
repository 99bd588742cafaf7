"""rrarm-export on the command line and what its folder promises: the files, the marker and rrarm-sim's
folder rules; the library builds with the strict flags through its Makefile (gcc, and clang where
present) and its CMakeLists.txt, the example runs clean under -fsanitize=address,undefined, the
objects hold no writable or relocated data (constant tables only) and call nothing but libm's
functions and memcpy/memset; the API's promises through the export's ctypes wrapper (params NULL are
the scenario's values, a re-tuned array is used, theta_hat(0) is among the parameters, two
controllers keep their own states, each documented return code); bad input (one line, exit 2,
nothing written), a controller the registry marks as not exportable refused naming why."""
from __future__ import annotations

import ctypes
import importlib.util
import json
import math
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
import pytest

from rrarm.cli.export import main
from rrarm.control.base import Stateless, trajectory_desired
from rrarm.control.registry import Certificate, ControllerEntry, register_controller, unregister_controller
from rrarm.model.spec_types import Spec
from tests.export.harness import STRICT

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
FILES = {"rrarm_ctrl.h", "rrarm_ctrl.c", "rrarm_ctrl_math.c", "rrarm_ctrl_math.h", "example.c", "Makefile",
         "CMakeLists.txt", "rrarm_ctrl.py", "README.md"}
LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "log10", "pow",
        "sqrt", "fabs", "floor", "ceil", "fmod", "fmin", "fmax", "sincos", "hypot", "cbrt", "erf", "expm1", "log1p",
        "round", "trunc", "copysign"}


def export(tmp_path, scenario="adaptive.yaml", *extra, out=None):
    out = out or tmp_path / "out"
    code = main([str(SCENARIOS / scenario), "--out", str(out), *extra])
    return code, out


def make(folder: Path, *targets, cc="gcc"):
    cflags = " ".join(("-O2", *STRICT))
    return subprocess.run(["make", "-s", "-C", str(folder), f"CC={cc}", f"CFLAGS={cflags}", *targets],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """scenarios/mrac.yaml exported and built with make (gcc, strict flags)."""
    tmp = tmp_path_factory.mktemp("export")
    code, out = export(tmp, "mrac.yaml")
    assert code == 0
    proc = make(out, "all")
    assert proc.returncode == 0, proc.stderr
    spec = importlib.util.spec_from_file_location("rrarm_ctrl_cli_test", out / "rrarm_ctrl.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return out, module


def test_the_folder_holds_the_files_and_the_marker(built, capsys):
    out, _ = built
    assert {p.name for p in out.iterdir()} >= FILES | {".rrarm-run"}
    marker = json.loads((out / ".rrarm-run").read_text())
    assert marker["tool"] == "rrarm-export" and set(marker["files"]) == FILES and marker["scenario"] == "mrac"
    header = (out / "rrarm_ctrl.h").read_text()
    for name in ("rrarm_ctrl_size", "rrarm_ctrl_init", "rrarm_ctrl_step", "rrarm_ctrl_n", "rrarm_ctrl_state_name"):
        assert re.search(rf"\b{name}\(", header), name


def test_the_example_runs_and_the_objects_use_libm_only(built):
    out, _ = built
    proc = subprocess.run([str(out / "rrarm_ctrl_example")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1] == "ok", proc.stdout + proc.stderr
    nm = subprocess.run(["nm", str(out / "rrarm_ctrl.o"), str(out / "rrarm_ctrl_math.o")], capture_output=True,
                        text=True, check=True).stdout
    kinds = {line.split()[-2] for line in nm.splitlines() if len(line.split()) >= 2}
    assert kinds <= {"T", "t", "R", "r", "U"}, kinds          # code, read-only data, undefined: no globals
    undefined = {line.split()[-1] for line in nm.splitlines() if line.split()[-2:-1] == ["U"]}
    assert undefined - {"rrarm_ctrl_math_step", "rrarm_ctrl_math_init"} <= LIBM | {"memcpy", "memset"}, undefined


@pytest.mark.parametrize("cc", ["clang"])
def test_other_compilers(tmp_path, cc):
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed")
    code, out = export(tmp_path, "hybrid.yaml")
    assert code == 0
    proc = make(out, "run", cc=cc)
    assert proc.returncode == 0, proc.stderr


def test_cmake_builds_the_example(tmp_path):
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    code, out = export(tmp_path, "force_unknown_stiffness.yaml", "--no-reference")
    assert code == 0
    build = tmp_path / "build"
    for cmd in (["cmake", "-S", str(out), "-B", str(build), "-DCMAKE_C_FLAGS=" + " ".join(STRICT)],
                ["cmake", "--build", str(build)]):
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = subprocess.run([str(build / "rrarm_ctrl_example")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "ok" in proc.stdout


def test_the_example_is_clean_under_the_sanitizers(tmp_path):
    code, out = export(tmp_path, "puma560_adaptive.yaml", "--controller", "adaptive")
    assert code == 0
    exe = tmp_path / "example_san"
    cmd = ["gcc", *STRICT, "-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=all", str(out / "example.c"), str(out / "rrarm_ctrl.c"), str(out / "rrarm_ctrl_math.c"),
           "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120,
                          env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=1", "UBSAN_OPTIONS": "halt_on_error=1"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "runtime error" not in proc.stderr and "ERROR: AddressSanitizer" not in proc.stderr
    assert proc.stdout.splitlines()[-1] == "ok"


def test_the_api_through_the_wrapper(built):
    out, module = built
    lib = str(out / "librrarm_ctrl.so")
    a, b = module.Controller(library=lib), module.Controller(library=lib)
    defaults = module.Controller.default_params(lib)
    assert a.params() == defaults and len(defaults) == module.N_PARAMS == len(a.param_names)
    assert a.state_names[:4] == ["y_m1", "y_m2", "yd_m1", "yd_m2"] and a.state_names[4] == "theta_hat1"
    lib_c = ctypes.CDLL(lib)
    lib_c.rrarm_ctrl_size.restype = ctypes.c_size_t
    assert lib_c.rrarm_ctrl_size() == 8 * int(re.search(r"MEMORY_DOUBLES (\d+)", (out / "rrarm_ctrl.h").read_text())[1])
    # theta_hat(0) is among the parameters: the states start there
    names = a.param_names
    theta0 = [names.index(f"controller.inner.theta_hat0[{i}]") for i in range(9)]
    tuned = list(defaults)
    for k, i in enumerate(theta0):
        tuned[i] = 0.1 * (k + 1)
    c = module.Controller(params=tuned, library=lib)
    assert c.states()[4:] == pytest.approx([0.1 * (k + 1) for k in range(9)], abs=0) and a.states()[4:] == [0.0] * 9
    # two controllers keep their own states; a re-tuned gain changes the torque
    K_D = names.index("controller.inner.K_D[0,0]")
    tuned[K_D] *= 2
    d = module.Controller(params=tuned, library=lib)
    q, qd = [0.1, -0.2], [0.3, 0.1]
    for k in range(3):
        tau_a, tau_b = a.step(k * module.PERIOD, q, qd), b.step(k * module.PERIOD, q, qd)
    assert tau_a == tau_b and a.states() == b.states()
    a.step(3 * module.PERIOD, q, qd)
    assert a.states() != b.states()
    assert d.step(0.0, q, qd) != c.step(0.0, q, qd)
    # return codes: a non-finite input changes nothing; a non-finite result does not advance the states
    before = b.states()
    with pytest.raises(module.ControllerError) as info:
        b.step(0.0, [math.nan, 0.0], qd)
    assert info.value.code == 2 and b.states() == before
    huge = list(defaults)
    huge[K_D] = 1e308
    e = module.Controller(params=huge, library=lib)
    with pytest.raises(module.ControllerError) as info:
        e.step(0.0, q, [1e10, 0.0])
    assert info.value.code == 3 and e.states() == module.Controller(params=huge, library=lib).states()
    with pytest.raises(module.ControllerError) as info:
        module.Controller(params=[math.inf] * module.N_PARAMS, library=lib)
    assert info.value.code == 2
    lib_c.rrarm_ctrl_step.argtypes = [ctypes.c_void_p, ctypes.c_double] + [ctypes.POINTER(ctypes.c_double)] * 3
    mem, arr = (ctypes.c_double * 4096)(), (ctypes.c_double * 2)()
    assert lib_c.rrarm_ctrl_step(mem, 0.0, arr, arr, arr) == 1        # memory init did not set up
    b.set_states([1.0] * module.N_STATES)
    assert b.states() == [1.0] * module.N_STATES


def test_a_second_export_replaces_the_first(tmp_path, capsys):
    code, out = export(tmp_path, "pd.yaml")
    assert code == 0
    code, out = export(tmp_path, "adaptive.yaml", "--prefix", "arm_ctl", out=out)
    assert code == 0
    assert {p.name for p in out.iterdir()} == (FILES - {"rrarm_ctrl_math.c", "rrarm_ctrl_math.h"}) | {
        "arm_ctl_math.c", "arm_ctl_math.h", ".rrarm-run"}
    assert "int arm_ctl_step(" in (out / "rrarm_ctrl.h").read_text()
    assert "wrote" in capsys.readouterr().out


# -- bad input ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Opaque(Stateless):
    """A law the registry marks as not exportable."""

    n: int = 2
    name: ClassVar[str] = "opaque"

    def law(self, t, q, qd, xc, ref):
        return 0 * q, np.zeros((0, 1))

    desired = staticmethod(trajectory_desired)


class OpaqueSpec(Spec):
    type: Literal["opaque"]

    def build(self, plant, robot=None):
        return Opaque()


@pytest.fixture
def opaque():
    register_controller(ControllerEntry(
        "opaque", Opaque, OpaqueSpec, space="joint", consumes=("q_d",), plant_spaces=("joint",), needs_robot=True,
        certificate=Certificate(title="none"), certified_law=lambda c, t, q, qd, xc, sig: (np.zeros(2), np.zeros(0)),
        exportable=False, export_note="its law calls a vendor library at run time", examples=lambda n, p: [{}]))
    try:
        yield
    finally:
        unregister_controller("opaque")


def _bad(tmp_path, capsys, args, *must):
    out = tmp_path / "out"
    code = main([*map(str, args), "--out", str(out)]) if "--out" not in args else main(list(map(str, args)))
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, lines
    for piece in must:
        assert piece in lines[0], (piece, lines[0])
    assert not out.exists() or any(p.name == "mine.txt" for p in out.iterdir())
    return lines[0]


def test_a_controller_that_cannot_be_exported_is_refused(tmp_path, capsys, opaque):
    path = tmp_path / "s.yaml"
    path.write_text("name: s\nreference: {type: sinusoid}\ncontroller: {type: opaque}\nsimulation: {t_final: 0.1}\n")
    _bad(tmp_path, capsys, [path], str(path), "controller.type", "opaque cannot be exported",
         "calls a vendor library at run time")


@pytest.mark.parametrize("args, must", [
    ([SCENARIOS / "puma560_adaptive.yaml"], ["compare", "--controller"]),
    ([SCENARIOS / "puma560_adaptive.yaml", "--controller", "pid"], ["--controller", "'pid'", "adaptive"]),
    ([SCENARIOS / "adaptive.yaml", "--prefix", "9lives"], ["--prefix", "not a C identifier"]),
    ([SCENARIOS / "adaptive.yaml", "--prefix", "a-b"], ["--prefix"]),
    ([SCENARIOS / "sweep_gains.yaml"], ["sweep file"]),
    ([ROOT / "no_such_file.yaml"], ["no_such_file.yaml"]),
])
def test_bad_arguments(tmp_path, capsys, args, must):
    _bad(tmp_path, capsys, args, *must)


def test_a_folder_with_the_users_files_is_not_touched(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    _bad(tmp_path, capsys, [SCENARIOS / "adaptive.yaml", "--out", out], "--out", "mine.txt")
    assert (out / "mine.txt").read_text() == "keep" and [p.name for p in out.iterdir()] == ["mine.txt"]


def test_out_refused_before_any_work(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("x")
    line = _bad(tmp_path, capsys, [SCENARIOS / "adaptive.yaml", "--out", target], "--out", "not a folder")
    assert target.read_text() == "x" and "rrarm-sim" not in line
