"""The runtime in fresh processes: no SymPy, the serialized fallback, the per-user compiled cache.

    import rrarm; rrarm.RRArm().H(...)        never imports sympy (nor derive/)
    RRARM_NO_COMPILE=1                          the serialized fallback, same numbers, no warning
    no compiler (CC missing), empty cache       the fallback with exactly one RuntimeWarning
    $XDG_CACHE_HOME/rrarm/                      where the extension is built, reused by the next process
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
EXT_SUFFIX = sysconfig.get_config_var("EXT_SUFFIX")

# Evaluates the arm at fixed states and reports what happened, as one JSON line.
PROBE = r"""
import json, sys, warnings
warnings.simplefilter("always")
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    import rrarm
    import rrarm.model.native as rn
    arm = rrarm.RRArm(m1=3.0, m2=1.5, L1=0.8, L2=0.6, lc1=0.3, lc2=0.25, I1=0.1, I2=0.03, g=9.0, d1=0.2, d2=0.1)
    arm2 = rrarm.RRArm()                       # a second arm: the warning must not repeat
    q, qd, x = [0.3, -0.7], [1.1, 0.4], [2.0, -3.0]
    values = {
        "H": arm.H(q).tolist(), "C": arm.C(q, qd).tolist(), "G": arm.G(q).tolist(),
        "fd": arm.forward_dynamics(q, qd, x).tolist(), "id": arm.inverse_dynamics(q, qd, x).tolist(),
        "Y": arm.Y(q, qd, x, q).tolist(), "theta": arm.theta.tolist(), "theta_b": arm.theta_b.tolist(),
        "fk": arm.fk(q).tolist(), "J": arm.J(q).tolist(), "H2": arm2.H(q).tolist(),
        "H_batch": arm.H_batch([q, qd]).tolist(),
    }
    fn = rn.native()
print(json.dumps({
    "values": values,
    "backend": type(fn).__name__,
    "module_file": getattr(fn, "__file__", None),
    "warnings": [[w.category.__name__, str(w.message)] for w in caught],
    "modules": sorted(m for m in sys.modules if m.split(".")[0] in ("sympy", "derive", "mpmath")),
}))
"""


def run_probe(tmp_path: Path, code: str = PROBE, **env_changes) -> dict:
    """Run ``code`` in a fresh interpreter from an empty working directory (so derive/ is not
    importable by accident); env_changes set (str) or remove (None) environment variables."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env.pop("RRARM_NO_COMPILE", None)
    for k, v in env_changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = str(v)
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    proc = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"probe failed:\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def libraries(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob(f"*{EXT_SUFFIX}") if p.is_file()) if folder.exists() else []


def source_tree_libraries() -> list[Path]:
    return [p for d in (ROOT / "generated", ROOT / "rrarm", ROOT / "derive") for p in d.rglob("*") if p.suffix in (".so", ".dylib", ".pyd", ".o")]


def assert_same_values(a: dict, b: dict, rtol=1e-13):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_allclose(np.array(a[k]), np.array(b[k]), rtol=rtol, atol=1e-13, err_msg=f"{k} differs")


@pytest.fixture(scope="module")
def compiled_run(tmp_path_factory):
    """The probe on the default (compiled, user-cache) path: the reference numbers."""
    return run_probe(tmp_path_factory.mktemp("compiled"))


# -- no sympy at run time --------------------------------------------------------------------------
def test_runtime_does_not_import_sympy(compiled_run):
    assert compiled_run["backend"] == "LazyBinding", compiled_run["warnings"]
    assert compiled_run["modules"] == [], f"the runtime imported {compiled_run['modules']}"


def test_fallback_does_not_import_sympy(tmp_path):
    out = run_probe(tmp_path, RRARM_NO_COMPILE=1)
    assert out["modules"] == [], f"the fallback imported {out['modules']}"


def test_sympy_check_detects_an_import(tmp_path):
    """Broken variant: a runtime that imports sympy is caught by the same probe."""
    out = run_probe(tmp_path, "import sympy\n" + PROBE)
    assert "sympy" in out["modules"]


# -- the serialized fallback ------------------------------------------------------------------------
def test_forced_fallback_same_numbers_no_warning(tmp_path, compiled_run):
    out = run_probe(tmp_path, RRARM_NO_COMPILE=1)
    assert out["backend"] == "SerializedFunctions"
    assert out["warnings"] == [], f"RRARM_NO_COMPILE=1 is a choice, not a failure: {out['warnings']}"
    assert_same_values(out["values"], compiled_run["values"])


def test_missing_compiler_warns_once(tmp_path, compiled_run):
    cache = tmp_path / "cache"
    out = run_probe(tmp_path, XDG_CACHE_HOME=cache, CC="/nonexistent/cc")
    assert out["backend"] == "SerializedFunctions"
    runtime = [w for w in out["warnings"] if w[0] == "RuntimeWarning"]
    assert len(runtime) == 1, f"expected exactly one RuntimeWarning, got {out['warnings']}"
    assert "serialized" in runtime[0][1], runtime[0][1]
    assert out["warnings"] == runtime, f"unexpected other warnings: {out['warnings']}"
    assert_same_values(out["values"], compiled_run["values"])
    assert libraries(cache) == []


# -- the compiled cache -----------------------------------------------------------------------------
def test_compiled_cache_location_and_reuse(tmp_path, compiled_run):
    before = source_tree_libraries()
    cache = tmp_path / "cache"
    first = run_probe(tmp_path, XDG_CACHE_HOME=cache)
    assert first["backend"] == "LazyBinding" and first["warnings"] == [], first["warnings"]
    libs = libraries(cache / "rrarm")
    assert len(libs) == 1, f"expected one compiled extension under {cache / 'rrarm'}, found {libs}"
    assert Path(first["module_file"]).resolve() == libs[0].resolve()
    assert libraries(cache) == libs, "something was compiled outside $XDG_CACHE_HOME/rrarm/"
    stamp = libs[0].stat().st_mtime_ns, libs[0].stat().st_ino
    assert_same_values(first["values"], compiled_run["values"], rtol=0)

    # A second process reuses it: no compiler is available to it, yet it gets the compiled module,
    # and the library is not rewritten.
    second = run_probe(tmp_path, XDG_CACHE_HOME=cache, CC="/nonexistent/cc")
    assert second["backend"] == "LazyBinding", f"second process did not reuse the cache: {second['warnings']}"
    assert second["warnings"] == []
    assert libraries(cache / "rrarm") == libs
    assert (libs[0].stat().st_mtime_ns, libs[0].stat().st_ino) == stamp, "the cached extension was rebuilt"
    assert_same_values(second["values"], first["values"], rtol=0)
    assert source_tree_libraries() == before, "compiled files were written into the source tree"


# Points the runtime at a copy of generated/ (argv[1]; the shipped robots are looked up there, the
# default robot 'rr' in its folder rr/) and reports D(p) from the compiled path.
POISON_PROBE = r"""
import json, sys, pathlib
folder = pathlib.Path(sys.argv[1])
import rrarm.model.generated as gf, rrarm.model.locate as locate, rrarm.model.native as rn
locate.generated_dir = lambda: folder
assert gf.robot_folder() == folder / "rr"
p = [1.0] * 9 + [0.25, 0.5]
try:
    fn = rn.native()
    out = {"backend": type(fn).__name__, "D": fn.D(p).tolist(), "D_ref": rn.SerializedFunctions().D(p).tolist()}
except Exception as exc:
    out = {"error": type(exc).__name__, "message": str(exc)}
print(json.dumps(out))
"""


def test_hand_edited_generated_never_poisons_the_cache(tmp_path):
    """A hand edit of generated/rr/rrarm_rr_dynamics.c is refused -- and after the edit is undone, the
    compiled extension must compute the committed code, not the edited one."""
    folder = tmp_path / "generated"
    shutil.copytree(ROOT / "generated", folder, ignore=shutil.ignore_patterns("__pycache__"))
    source = folder / "rr" / "rrarm_rr_dynamics.c"
    original = source.read_text()
    marker = "a0=rrarm_in0[9];"      # D11 = p[9] = d1 in rrarm_rr_D
    assert original.count(marker) == 1, "the generated rrarm_rr_D changed shape: update this test's edit"
    source.write_text(original.replace(marker, "a0=2.*rrarm_in0[9];"))
    cache = tmp_path / "cache"

    edited = run_probe(tmp_path, POISON_PROBE.replace("sys.argv[1]", repr(str(folder))), XDG_CACHE_HOME=cache)
    assert edited.get("error") == "GeneratedCodeError", f"hand-edited generated/ was accepted: {edited}"

    source.write_text(original)                 # e.g. `git checkout generated/rr/`
    restored = run_probe(tmp_path, POISON_PROBE.replace("sys.argv[1]", repr(str(folder))), XDG_CACHE_HOME=cache)
    assert "error" not in restored, restored
    assert restored["backend"] == "LazyBinding"
    assert restored["D"] == restored["D_ref"], (
        f"the compiled extension cached while generated/ was hand-edited is reused after the edit was "
        f"undone: D = {restored['D']}, the committed code gives {restored['D_ref']}")
