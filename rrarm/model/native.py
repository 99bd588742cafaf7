"""The compiled inner loop: a robot's generated functions behind a cached CPython extension.

One extension per robot (generated/<robot>/<prefix>module.c, module _rrarm_native_<robot>), so
several robots load into one process.  It takes numpy buffers and calls the generated functions
directly: ~0.2 us per call from Python, where CasADi's generic call path costs 8-50 us (argument
conversion).  The extension itself holds no dynamics: each function's entry point is a
trampoline through a slot, and a function is compiled (rrarm.model.compiled, its own unit of the
generated C) and its slot set the first time it is used -- a Robot.load of a 7-joint arm compiles
the CPython binding in a fraction of a second, and robot.H(q) then H alone.  The extension is
compiled with the system C compiler into $XDG_CACHE_HOME/rrarm/native/<key>/ (default ~/.cache)
and reused once its checksum record matches (rrarm.model.ccompile); without a compiler, the
serialized CasADi Functions are used instead, with one warning.
"""
from __future__ import annotations

import ctypes
import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import sysconfig
from functools import lru_cache
from pathlib import Path

import numpy as np

from rrarm.model import compiled
from rrarm.model.ccompile import CFLAGS, CompilerError, build_shared_library, cache_root, cached_library, warn_no_compiler
from rrarm.model.generated import DEFAULT_ROBOT, files_digest, load_function, manifest, robot_folder
from rrarm.model.symbolic import NO_COMPILE_ENV   # RRARM_NO_COMPILE=1 forces the serialized-Function fallback

LAYOUT = b"rrarm extension: trampolines, functions bound on first use"


def build_key(robot=DEFAULT_ROBOT) -> str:
    """The manifest's hash plus the interpreter ABI: a new derivation or Python gets a new build."""
    text = (robot_folder(robot) / "manifest.json").read_bytes() + sysconfig.get_config_var("EXT_SUFFIX").encode() + LAYOUT
    return hashlib.sha256(text).hexdigest()[:16]


def extension_path(robot=DEFAULT_ROBOT) -> Path:
    module = manifest(robot)["module"]
    return cache_root() / "native" / build_key(robot) / (module + sysconfig.get_config_var("EXT_SUFFIX"))


def trampolines(robot=DEFAULT_ROBOT) -> str:
    """C of the extension's entry points: every generated function F of the robot is
    ``int F(arg, res, iw, w, mem)`` calling through the slot ``rrarm_slot_F``, which
    LazyBinding sets to F's compiled code (a NULL slot fails the call: "evaluation failed")."""
    lines = ["/* Entry points of the generated functions, bound on first use (rrarm/model/native.py). */",
             "typedef int (*rrarm_fn)(const double**, double**, long long int*, double*, int);"]
    for name in sorted(manifest(robot)["functions"]):
        lines += [f"rrarm_fn rrarm_slot_{name};",
                  f"int {name}(const double** arg, double** res, long long int* iw, double* w, int mem) "
                  f"{{ return rrarm_slot_{name} ? rrarm_slot_{name}(arg, res, iw, w, mem) : 1; }}"]
    return "\n".join(lines) + "\n"


def compile_extension(target: Path | None = None, robot=DEFAULT_ROBOT) -> Path:
    """The robot's cached extension (<prefix>module.c, which includes <prefix>dynamics.h, and the
    trampolines), verified against its record (built first if missing or failing the check);
    given ``target``, a fresh build there instead, over the whole <prefix>dynamics.c (no cache,
    no record, no lazy binding: the plain build of the same functions)."""
    src, info = robot_folder(robot), manifest(robot)
    prefix = info["prefix"]
    include_dirs = [str(src), sysconfig.get_paths()["include"], np.get_include()]
    if target is not None:
        return build_shared_library([src / f"{prefix}dynamics.c", src / f"{prefix}module.c"], target,
                                    include_dirs=include_dirs)
    path = extension_path(robot)
    text = trampolines(robot)
    digest = hashlib.sha256((files_digest([f"{prefix}module.c", f"{prefix}dynamics.h"], robot) + text).encode()).hexdigest()
    build = dict(sources=[src / f"{prefix}module.c"], written={f"{prefix}trampolines.c": text},
                 include_dirs=include_dirs, what=f"{info['robot']}'s CPython binding")
    if mvec_available():
        try:
            return cached_library("native", path.parent.name, path.name, digest, flags=MVEC_FLAGS, **build)
        except CompilerError:
            pass                      # an older or unusual toolchain: the plain build, same numbers
    return cached_library("native", path.parent.name, path.name, digest, flags=EXTENSION_FLAGS, **build)


# The batch path's vectorised sin/cos (derive/templates/rrarm_module.c::sincos_block) through
# glibc's libmvec, which x86-64 glibc >= 2.22 ships; elsewhere a plain loop.
# -Bsymbolic: the module's calls reach its own trampolines, whatever else the process has loaded.
EXTENSION_FLAGS = (*CFLAGS, "-Wl,-Bsymbolic")
MVEC_FLAGS = (*EXTENSION_FLAGS, "-DRRARM_USE_MVEC", "-lmvec")


def mvec_available() -> bool:
    libc, version = platform.libc_ver()
    try:
        new_enough = tuple(int(x) for x in version.split(".")[:2]) >= (2, 22)
    except ValueError:
        new_enough = False
    return platform.machine() == "x86_64" and libc == "glibc" and new_enough


def _import_extension(path: Path, module_name: str):
    loader = importlib.machinery.ExtensionFileLoader(module_name, str(path))
    spec = importlib.util.spec_from_file_location(module_name, str(path), loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


class SerializedFunctions:
    """Fallback with the extension's interface, over CasADi's generic call path (slow)."""

    def __init__(self, robot=DEFAULT_ROBOT):
        info_all = manifest(robot)
        self.input_hash = info_all["input_hash"]
        for name, info in info_all["functions"].items():
            short = name.removeprefix(info_all["prefix"])
            f = load_function(name, robot)
            setattr(self, short, self._single(f, info))
            setattr(self, short + "_batch", self._batch(f, info))

    @staticmethod
    def _check(f, args, info, batch):
        if len(args) != len(info["inputs"]):      # as the extension: zip() below would drop or ignore arguments
            raise TypeError(f"{f.name()}() takes {len(info['inputs'])} arguments, got {len(args)}")
        out = []
        n_states = None
        for a, spec in zip(args, info["inputs"]):
            try:
                a = np.asarray(a, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{f.name()}: argument '{spec['name']}' is not convertible to a float array") from None
            n = spec["shape"][0] * spec["shape"][1]
            shared = spec["name"] == "p" or not batch
            if (a.shape != (n,)) if shared else (a.ndim != 2 or a.shape[1] != n):
                raise ValueError(f"{f.name()}: argument '{spec['name']}' has shape {a.shape}, expected "
                                 f"{(n,) if shared else ('N', n)}")
            if not shared:
                if n_states is not None and a.shape[0] != n_states:
                    raise ValueError(f"{f.name()}: argument '{spec['name']}' has {a.shape[0]} states, the others {n_states}")
                n_states = a.shape[0]
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{f.name()}: argument '{spec['name']}' contains NaN or Inf")
            out.append(a)
        return out

    @classmethod
    def _single(cls, f, info):
        def call(*args):
            res = np.array(f(*cls._check(f, args, info, False)))
            return res.ravel() if res.shape[1] == 1 else res
        return call

    @classmethod
    def _batch(cls, f, info):
        def call(*args):
            args = cls._check(f, args, info, True)
            n = next((a.shape[0] for a, s in zip(args, info["inputs"]) if s["name"] != "p"), 1)
            rows, c = f.size1_out(0), f.size2_out(0)
            if n == 0:
                return np.empty((0, rows) if c == 1 else (0, rows, c))
            cols = [a.T if a.ndim == 2 else a for a in args]
            res = np.array(f.map(n)(*cols))           # (rows, cols * n), column blocks per state
            res = res.reshape(rows, n, c).transpose(1, 0, 2)
            return res[:, :, 0] if c == 1 else res
        return call


class LazyBinding:
    """The extension's methods (``H``, ``H_batch``, ...), each bound to its compiled function on
    first use -- with its trig-free twin, which the batch path calls -- and from then on the
    extension's own method, found by an attribute look-up."""

    def __init__(self, module, path: Path, folder: Path):
        info = manifest(folder)
        self._module, self._folder, self._prefix = module, folder, info["prefix"]
        self._names = frozenset(info["functions"])
        self._slots = ctypes.CDLL(str(path))           # the loaded extension (the same handle)
        self._libraries = {}                          # kept: their code is called through the slots
        self.input_hash, self.__file__ = module.input_hash, module.__file__

    def __getattr__(self, name: str):
        short = name.removesuffix("_batch")
        full = self._prefix + short
        if name.startswith("_") or full not in self._names:
            raise AttributeError(f"{self._module.__name__} has no function {name}")
        twins = [f for f in (full, full + "_sc") if f in self._names]
        try:
            for fname, lib in compiled.libraries(self._folder, twins).items():
                code = self._libraries.setdefault(lib, ctypes.CDLL(str(lib)))
                ctypes.c_void_p.in_dll(self._slots, f"rrarm_slot_{fname}").value = \
                    ctypes.cast(getattr(code, fname), ctypes.c_void_p).value
        except (CompilerError, OSError) as exc:
            warn_no_compiler(str(exc).splitlines()[0])
            fallback = SerializedFunctions(self._folder)
            for suffix in ("", "_batch"):
                setattr(self, short + suffix, getattr(fallback, short + suffix))
            return getattr(self, name)
        for suffix in ("", "_batch"):
            setattr(self, short + suffix, getattr(self._module, short + suffix))
        return getattr(self, name)


def native(robot=DEFAULT_ROBOT):
    """The robot's compiled extension (built on first use, cached), or the serialized fallback."""
    return _native(robot_folder(robot))


@lru_cache(maxsize=None)
def _native(folder: Path):
    if os.environ.get(NO_COMPILE_ENV):
        return SerializedFunctions(folder)
    info = manifest(folder)   # verify the folder before building from it: a hand-edited file never reaches the cache
    try:
        # compile_extension verifies the cached file's checksum first: importing a truncated
        # library can kill the process (SIGBUS in the dynamic loader), beyond any except clause.
        path = compile_extension(robot=folder)
        module = _import_extension(path, info["module"])
    except (OSError, CompilerError, ImportError) as exc:
        warn_no_compiler(str(exc).splitlines()[0])
        return SerializedFunctions(folder)
    if module.input_hash != info["input_hash"]:
        raise RuntimeError(f"cached extension {path} does not match {folder}: delete {path.parent}")
    return LazyBinding(module, path, folder)


native.cache_clear = _native.cache_clear   # tests switch backends between calls
