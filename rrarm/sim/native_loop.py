"""The compiled loop's functions called straight from their library through ctypes, for batches
on several threads (rrarm.sim.batch).

CasADi's FunctionBuffer keeps Python's lock while the compiled code runs, and its "thread" map
of the loaded library measured no faster than its serial map, so threads of a batch call the
generated C themselves: ctypes releases the lock during a foreign call, and the generated
functions are reentrant -- all their working memory (arg, res, iw, w) is passed in, and each
caller here has its own.  The signature is CasADi's C API for generated code:

    int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem)
    int f_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w)
"""
from __future__ import annotations

import ctypes
from functools import lru_cache

import numpy as np

_INT = ctypes.c_longlong           # casadi_int of CasADi's generated code (long long int)
_PTR = ctypes.POINTER(ctypes.c_void_p)


@lru_cache(maxsize=32)
def _library(path: str):
    return ctypes.CDLL(path)


class NativeCall:
    """call(*inputs, *outputs) of the generated function ``name`` of the library at ``path``, on
    C-contiguous float64 arrays, with working memory of its own (one per thread)."""

    def __init__(self, path: str, name: str, n_in: int, n_out: int):
        lib = _library(str(path))
        self.f = getattr(lib, name)
        self.f.argtypes = [_PTR, _PTR, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        self.f.restype = ctypes.c_int
        work = getattr(lib, name + "_work")
        work.argtypes = [ctypes.POINTER(_INT)] * 4
        sizes = [_INT() for _ in range(4)]
        if work(*(ctypes.byref(s) for s in sizes)):
            raise RuntimeError(f"{name}_work failed")
        sz_arg, sz_res, sz_iw, sz_w = (s.value for s in sizes)
        self.n_in, self.n_out = n_in, n_out
        self.arg = (ctypes.c_void_p * max(sz_arg, n_in))()
        self.res = (ctypes.c_void_p * max(sz_res, n_out))()
        self.iw = np.zeros(sz_iw + 1, dtype=np.int64)
        self.w = np.zeros(sz_w + 1)

    def __call__(self, *arrays) -> None:
        for i in range(self.n_in):
            self.arg[i] = arrays[i].ctypes.data
        for i in range(self.n_out):
            self.res[i] = arrays[self.n_in + i].ctypes.data
        if self.f(self.arg, self.res, self.iw.ctypes.data, self.w.ctypes.data, 0):
            raise RuntimeError("the compiled closed loop failed")
