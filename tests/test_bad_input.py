"""Bad input raises ValueError naming the argument (docs/design.md §4), on the compiled path and on
the serialized fallback alike: physical parameters, per-call arrays and batch arrays."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

import rrarm

NAMES = ("m1", "m2", "L1", "L2", "lc1", "lc2", "I1", "I2", "g", "d1", "d2")


# -- physical parameters ---------------------------------------------------------------------------
BAD_PARAMETERS = [
    ("m1", 0.0), ("m1", -1.0), ("m2", 0), ("m2", -2.5),
    ("L1", 0.0), ("L2", -0.5), ("lc1", 0.0), ("lc2", -0.1),
    ("I1", -0.1), ("I2", -1e-9), ("d1", -0.2), ("g", -9.81),
    ("m1", math.nan), ("L2", math.inf), ("I1", -math.inf), ("g", math.nan), ("d2", math.inf), ("lc1", np.nan),
    ("m1", "10"), ("L1", None), ("I2", [0.1]), ("g", True), ("d1", 1j), ("m2", object()),
]


def _value_id(v) -> str:
    """A test id that is the same in every process (an object's repr carries its address)."""
    return f"<{type(v).__name__}>" if type(v) is object else repr(v)


@pytest.mark.parametrize("name, value", BAD_PARAMETERS, ids=[f"{n}={_value_id(v)}" for n, v in BAD_PARAMETERS])
def test_bad_parameter_names_it(arm_backend, name, value):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        rrarm.RRArm(**{name: value})


@pytest.mark.parametrize("name, value", [("m1", -1.0), ("I2", -0.1), ("g", math.nan)])
def test_bad_parameter_through_params_object(arm_backend, name, value):
    """RRArm(params, **overrides) validates the overrides too."""
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        rrarm.RRArm(rrarm.ArmParameters(), **{name: value})


@pytest.mark.parametrize("kwargs", [{}, {"I1": 0.0, "I2": 0.0, "g": 0.0, "d1": 0.0, "d2": 0.0},
                                    {"m1": 1, "L1": np.float32(0.5), "lc1": np.int64(1)}],
                         ids=["defaults", "zeros_allowed", "numpy_and_int"])
def test_valid_parameters_accepted(arm_backend, kwargs):
    """The other side of the boundary: zero inertia, gravity and friction, ints and numpy scalars."""
    arm = rrarm.RRArm(**kwargs)
    assert arm.p.dtype == np.float64 and np.all(np.isfinite(arm.p))
    assert np.all(np.linalg.eigvalsh(arm.H([0.1, 0.2])) > 0)


# -- per-call arrays -------------------------------------------------------------------------------
GOOD = np.array([0.3, -0.2])
CALLS = {   # method -> its state arguments' names
    "H": ("q",), "C": ("q", "qd"), "G": ("q",), "fk": ("q",), "J": ("q",), "Jdot": ("q", "qd"),
    "forward_dynamics": ("q", "qd", "tau"), "inverse_dynamics": ("q", "qd", "qdd"),
    "Y": ("q", "qd", "qrd", "qrdd"), "Y_friction": ("q", "qd", "qrd", "qrdd"), "Y_b": ("q", "qd", "qrd", "qrdd"),
}
BAD_ARRAYS = {
    "length_3": np.array([0.1, 0.2, 0.3]),
    "length_1": np.array([0.1]),
    "matrix_2x2": np.eye(2),
    "column_2x1": np.array([[0.1], [0.2]]),
    "scalar": np.float64(0.1),
    "empty": np.array([]),
    "nan": np.array([np.nan, 0.0]),
    "inf": np.array([0.0, np.inf]),
    "minus_inf": np.array([-np.inf, 1.0]),
    "strings": ["a", "b"],
}


def cases():
    for method, names in CALLS.items():
        for pos, arg in enumerate(names):
            for kind in BAD_ARRAYS:
                if kind in ("length_1", "column_2x1", "minus_inf", "empty", "strings") and pos > 0:
                    continue          # keep the matrix small: the rarer kinds on the first argument only
                yield pytest.param(method, pos, arg, kind, id=f"{method}-{arg}-{kind}")


@pytest.mark.parametrize("method, pos, arg, kind", list(cases()))
def test_bad_array_names_argument(arm_backend, method, pos, arg, kind):
    arm = rrarm.RRArm()
    args = [GOOD.copy() for _ in CALLS[method]]
    args[pos] = BAD_ARRAYS[kind]
    with pytest.raises(ValueError, match=f"'{re.escape(arg)}'"):
        getattr(arm, method)(*args)


def test_good_arrays_pass(arm_backend):
    """The other side: every method accepts (2,) floats, lists and integer arrays."""
    arm = rrarm.RRArm()
    for method, names in CALLS.items():
        for good in (GOOD, GOOD.tolist(), np.array([1, -2])):
            out = getattr(arm, method)(*[good] * len(names))
            assert np.all(np.isfinite(out)), method


# -- batch arrays ----------------------------------------------------------------------------------
BATCH_CALLS = {"H_batch": ("q",), "C_batch": ("q", "qd"), "G_batch": ("q",), "fk_batch": ("q",), "J_batch": ("q",),
               "forward_dynamics_batch": ("q", "qd", "tau"), "inverse_dynamics_batch": ("q", "qd", "qdd"),
               "Y_batch": ("q", "qd", "qrd", "qrdd"), "Y_b_batch": ("q", "qd", "qrd", "qrdd")}
N = 5
BAD_BATCH = {
    "trailing_3": np.zeros((N, 3)),
    "trailing_1": np.zeros((N, 1)),
    "one_state_1d": np.zeros(2),
    "transposed": np.zeros((2, N)),
    "three_dims": np.zeros((N, 2, 1)),
    "nan": np.where(np.arange(2 * N).reshape(N, 2) == 7, np.nan, 0.0),
    "inf": np.where(np.arange(2 * N).reshape(N, 2) == 3, np.inf, 0.0),
}


def batch_cases():
    for method, names in BATCH_CALLS.items():
        for pos, arg in enumerate(names):
            for kind in BAD_BATCH:
                if pos > 0 and kind in ("trailing_1", "three_dims"):
                    continue
                yield pytest.param(method, pos, arg, kind, id=f"{method}-{arg}-{kind}")


@pytest.mark.parametrize("method, pos, arg, kind", list(batch_cases()))
def test_bad_batch_names_argument(arm_backend, method, pos, arg, kind):
    arm = rrarm.RRArm()
    args = [np.zeros((N, 2)) for _ in BATCH_CALLS[method]]
    args[pos] = BAD_BATCH[kind]
    with pytest.raises(ValueError, match=f"'{re.escape(arg)}'"):
        getattr(arm, method)(*args)


@pytest.mark.parametrize("method", [m for m, names in BATCH_CALLS.items() if len(names) > 1])
@pytest.mark.parametrize("other_n", [N - 1, 1, N + 3], ids=["fewer", "one", "more"])
def test_batch_mismatched_N_names_argument(arm_backend, method, other_n):
    """Batch arguments with different numbers of states are refused (not broadcast, not a
    RuntimeError from CasADi), naming an argument of the mismatch."""
    arm = rrarm.RRArm()
    names = BATCH_CALLS[method]
    args = [np.zeros((N, 2)) for _ in names]
    args[-1] = np.zeros((other_n, 2))
    pattern = "|".join(f"'{n}'" for n in names)
    with pytest.raises(ValueError, match=pattern):
        getattr(arm, method)(*args)


def test_good_batches_pass(arm_backend):
    arm = rrarm.RRArm()
    for method, names in BATCH_CALLS.items():
        out = getattr(arm, method)(*[np.full((N, 2), 0.25)] * len(names))
        assert out.shape[0] == N and np.all(np.isfinite(out)), method


# -- the raw backends (generated function tables), including p --------------------------------------
@pytest.mark.parametrize("bad_p, what", [(np.ones(10), "short"), (np.ones((11, 1)), "column"),
                                         (np.r_[np.ones(10), np.nan], "nan")], ids=["short", "column", "nan"])
@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
def test_backend_bad_p_names_it(backend, bad_p, what, batch):
    q = np.zeros((N, 2)) if batch else np.zeros(2)
    f = backend.H_batch if batch else backend.H
    with pytest.raises(ValueError, match="'p'"):
        f(q, bad_p)


def test_backend_bad_q_names_it(backend):
    p = rrarm.RRArm().p
    with pytest.raises(ValueError, match="'q'"):
        backend.H(np.zeros(3), p)
    with pytest.raises(ValueError, match="'qd'"):
        backend.C_batch(np.zeros((N, 2)), np.zeros((N, 3)), p)
    with pytest.raises(ValueError, match="'qrdd'"):
        backend.Y(np.zeros(2), np.zeros(2), np.zeros(2), np.array([0.0, np.nan]), p)


@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
def test_backend_wrong_argument_count_is_a_type_error(backend, batch):
    """Both backends refuse a call with an argument missing (the regressors' p, added with robots
    as data) or one too many, instead of evaluating without it."""
    p = rrarm.RRArm().p
    z = np.zeros((N, 2)) if batch else np.zeros(2)
    Y = backend.Y_batch if batch else backend.Y
    with pytest.raises(TypeError, match="takes 5 arguments, got 4"):
        Y(z, z, z, z)
    with pytest.raises(TypeError, match="takes 2 arguments, got 3"):
        (backend.H_batch if batch else backend.H)(z, p, p)


def test_unknown_parameter_keyword_is_a_value_error_naming_it():
    import rrarm
    with pytest.raises(ValueError, match="m3"):
        rrarm.RRArm(m3=1.0)
