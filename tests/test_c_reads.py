"""derive/c_reads.py: the generated C with plain input reads computes what CasADi's own text computes,
to the bit, and a null input still reads as zeros."""
from __future__ import annotations

import ctypes
import re
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from derive.c_reads import LayoutError, plain_input_reads

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")

_REAL_P = ctypes.POINTER(ctypes.c_double)


def _functions():
    """Two functions of two inputs (trig of q, products with p; p's nonzeros read out of order)."""
    q, p = ca.SX.sym("q", 3), ca.SX.sym("p", 4)
    f = ca.Function("t_f", [q, p], [ca.vertcat(p[3] * ca.sin(q[0]) + p[1] * ca.cos(q[0]) * q[2],
                                               ca.cos(q[1]) * ca.sin(q[1]) + p[0] ** 2 + q[0])], ["q", "p"], ["y"])
    g = ca.Function("t_g", [q, p], [ca.mtimes(ca.diag(p[:3]), ca.sin(q)) + p[3]], ["q", "p"], ["z"])
    return f, g


def _library(tmp_path, name, text):
    src = tmp_path / f"{name}.c"
    src.write_text(text)
    lib = tmp_path / f"lib{name}.so"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-Wall", "-Werror", "-Wno-unused-function", str(src), "-o",
                    str(lib), "-lm"], check=True, capture_output=True)
    return ctypes.CDLL(str(lib))


def _call(lib, f, inputs):
    """f's C entry point in lib on inputs (None: a null pointer), its output."""
    fn = getattr(lib, f.name())
    fn.restype = ctypes.c_int
    arrays = [None if x is None else np.ascontiguousarray(x, float) for x in inputs]
    arg = (_REAL_P * max(f.sz_arg(), 1))(*[ctypes.cast(None, _REAL_P) if a is None else a.ctypes.data_as(_REAL_P)
                                           for a in arrays])
    out = np.zeros(f.nnz_out(0))
    res = (_REAL_P * max(f.sz_res(), 1))(out.ctypes.data_as(_REAL_P))
    iw = (ctypes.c_longlong * max(f.sz_iw(), 1))()
    w = (ctypes.c_double * max(f.sz_w(), 1))()
    assert fn(arg, res, iw, w, 0) == 0
    return out


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("c_reads")
    cg = ca.CodeGenerator("t_cg.c")
    for f in _functions():
        cg.add(f)
    cg.generate(str(tmp) + "/")
    casadi_text = (tmp / "t_cg.c").read_text()
    plain_text = plain_input_reads(casadi_text)
    return casadi_text, plain_text, _library(tmp, "casadi", casadi_text), _library(tmp, "plain", plain_text)


def test_no_conditional_read_is_left(libraries):
    casadi_text, plain_text, _, _ = libraries
    conditional = re.compile(r"arg\[\d+\]\? arg\[\d+\]\[\d+\] : 0")
    assert conditional.search(casadi_text), "CasADi's text has no conditional reads: the test reads nothing"
    assert not conditional.search(plain_text)
    # one null test per input and function, at its top
    assert plain_text.count(" ? arg[") == 4


def test_same_numbers_to_the_bit(libraries):
    _, _, casadi_lib, plain_lib = libraries
    rng = np.random.default_rng(3)
    for f in _functions():
        for _ in range(20):
            q, p = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 4)
            plain = _call(plain_lib, f, [q, p])
            np.testing.assert_array_equal(plain, _call(casadi_lib, f, [q, p]))
            np.testing.assert_allclose(plain, np.asarray(f(q, p)).ravel(), rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("null", [0, 1])
def test_a_null_input_reads_as_zeros(libraries, null):
    _, _, casadi_lib, plain_lib = libraries
    rng = np.random.default_rng(4)
    for f in _functions():
        inputs = [rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 4)]
        zeroed = [np.zeros_like(x) if i == null else x for i, x in enumerate(inputs)]
        with_null = [None if i == null else x for i, x in enumerate(inputs)]
        expected = np.asarray(f(*zeroed)).ravel()
        assert np.abs(expected - np.asarray(f(*inputs)).ravel()).max() > 1e-3, "the input does not matter"
        np.testing.assert_array_equal(_call(plain_lib, f, with_null), _call(casadi_lib, f, with_null))
        np.testing.assert_allclose(_call(plain_lib, f, with_null), expected, rtol=1e-15, atol=1e-15)


def test_an_unexpected_signature_is_refused(libraries):
    casadi_text = libraries[0]
    changed = casadi_text.replace("(const casadi_real** arg, casadi_real** res", "(const casadi_real** args, casadi_real** res", 1)
    with pytest.raises(LayoutError):
        plain_input_reads(changed)
