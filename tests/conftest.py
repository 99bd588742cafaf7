"""Shared fixtures: cached derivations (SymPy, build time), the two runtime backends (compiled
extension and serialized CasADi fallback), seeded random states and parameters, and batched
lambdified SymPy references.

The derivations are session-scoped: the RR derivation takes ~0.2 s and the 3-link one ~0.3 s,
so every test that needs one shares the same object.  derive/ is installed with the project (a
package of pyproject.toml, build-time only: rrarm never imports it); the project root is put first on
sys.path too, so that the tests import the derive/ of this source tree.
"""
from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

PARAMETER_NAMES = ("m1", "m2", "L1", "L2", "lc1", "lc2", "I1", "I2", "g", "d1", "d2")


# -- derivations (sympy) ----------------------------------------------------------------------
@pytest.fixture(scope="session")
def rr():
    """derive_chain(2): the RR arm of the paper."""
    from derive.pipeline import derive_chain
    return derive_chain(2)


@pytest.fixture(scope="session")
def chain3():
    from derive.pipeline import derive_chain
    return derive_chain(3)


@pytest.fixture(scope="session", params=[2, 3], ids=["RR", "RRR"])
def chain_n(request, rr, chain3):
    """The derivation for 2 and 3 links (identity tests run on both)."""
    return {2: rr, 3: chain3}[request.param]


# -- runtime backends -------------------------------------------------------------------------
@pytest.fixture(scope="session")
def compiled():
    """The compiled CPython extension.  A test of the compiled path must not silently run on
    the fallback, so a missing compiler is a failure here, not a skip."""
    import rrarm.model.native as rn
    module = rn.native()
    assert not isinstance(module, rn.SerializedFunctions), (
        "rrarm.model.native.native() fell back to the serialized functions: the compiled path is not tested")
    return module


@pytest.fixture(scope="session")
def serialized():
    from rrarm.model.native import SerializedFunctions
    return SerializedFunctions()


@pytest.fixture(params=["compiled", "serialized"])
def backend(request):
    """Either runtime path, with the extension's interface (F(args..., p), F_batch(...))."""
    return request.getfixturevalue(request.param)


@pytest.fixture(params=["compiled", "serialized"])
def arm_backend(request, monkeypatch):
    """Makes rrarm.RRArm() use the compiled path or (RRARM_NO_COMPILE=1) the fallback.
    Yields the backend's name; native()'s per-process cache is cleared on both sides."""
    import rrarm.model.native as rn
    if request.param == "serialized":
        monkeypatch.setenv(rn.NO_COMPILE_ENV, "1")
    else:
        monkeypatch.delenv(rn.NO_COMPILE_ENV, raising=False)
    rn.native.cache_clear()
    yield request.param
    monkeypatch.undo()
    rn.native.cache_clear()


# -- random data --------------------------------------------------------------------------------
def random_parameters(rng: np.random.Generator, n: int = 2, zero_inertia: bool = False) -> np.ndarray:
    """Random positive physical parameters in the order of p: m, L, lc, I, g, d (n each, g one)."""
    m = rng.uniform(0.3, 5.0, n)
    L = rng.uniform(0.2, 2.0, n)
    lc = L * rng.uniform(0.1, 1.0, n)
    inertia = np.zeros(n) if zero_inertia else rng.uniform(0.01, 1.0, n)
    g = rng.uniform(1.0, 15.0, 1)
    d = rng.uniform(0.1, 3.0, n)
    return np.concatenate([m, L, lc, inertia, g, d])


def random_states(rng: np.random.Generator, count: int, n: int = 2, scale: float = 3.0) -> np.ndarray:
    """(count, n) uniform in [-scale, scale]."""
    return rng.uniform(-scale, scale, (count, n))


def relative_error(got: np.ndarray, ref: np.ndarray) -> float:
    """Largest per-state error relative to the state's largest reference entry (inf norms over
    every axis but the first), so near-zero entries are not divided by ~0."""
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    assert got.shape == ref.shape, f"shape {got.shape} != reference shape {ref.shape}"
    axes = tuple(range(1, ref.ndim))
    num = np.max(np.abs(got - ref), axis=axes) if axes else np.abs(got - ref)
    den = np.max(np.abs(ref), axis=axes) if axes else np.abs(ref)
    return float(np.max(num / np.maximum(den, 1e-300)))


@pytest.fixture(scope="session")
def helpers():
    """random_parameters, random_states, relative_error, PARAMETER_NAMES as attributes
    (conftest.py is not a module the tests import)."""
    return SimpleNamespace(random_parameters=random_parameters, random_states=random_states,
                           relative_error=relative_error, PARAMETER_NAMES=PARAMETER_NAMES)


# -- lambdified sympy references -----------------------------------------------------------------
def batch_lambdify(args: list, matrix):
    """f(*arrays) -> (N, rows, cols) for a sympy matrix in the symbols ``args``; each argument
    array has shape (N,) (a state coordinate) or is a scalar (a parameter).  Constant entries
    are broadcast so that every entry has N values."""
    import sympy as sp
    matrix = sp.Matrix(matrix)
    rows, cols = matrix.shape
    f = sp.lambdify(args, list(matrix), "numpy", cse=True)

    def call(*values):
        n = max((np.size(v) for v in values), default=1)
        flat = [np.broadcast_to(np.asarray(e, float), (n,)) for e in f(*values)]
        return np.stack(flat, axis=-1).reshape(n, rows, cols)
    return call


@pytest.fixture(scope="session")
def sympy_reference(rr):
    """name -> reference(inputs: dict of arrays) -> (N, rows, cols) for every generated function
    of the RR arm (generated/rr/), straight from the SymPy derivation (no CasADi involved).  Inputs
    are the generated functions' inputs: state arrays (N, 2) and p (11,)."""
    import sympy as sp
    c, dyn, reg, reg_f, base = rr.chain, rr.dynamics, rr.regressor, rr.regressor_friction, rr.base
    q, qd, p = list(c.q), list(c.qd), list(c.parameters)
    qrd, qrdd = list(reg.qrd), list(reg.qrdd)
    qdd = list(sp.symbols("qdd1:3", real=True))
    theta_b = base.theta_b.subs(dict(zip(reg.theta, reg.theta_expr)))
    tau_id = dyn.H * sp.Matrix(qdd) + (dyn.C + dyn.D) * c.qd + dyn.G
    spec = {
        "H": (["q", "p"], [q, p], dyn.H),
        "C": (["q", "qd", "p"], [q, qd, p], dyn.C),
        "G": (["q", "p"], [q, p], dyn.G),
        "D": (["p"], [p], dyn.D),
        # The regressors take p too (eq. 22's Y does not depend on it; a standard-parameter Y would).
        "Y": (["q", "qd", "qrd", "qrdd", "p"], [q, qd, qrd, qrdd, p], reg.Y),
        "Y_friction": (["q", "qd", "qrd", "qrdd", "p"], [q, qd, qrd, qrdd, p], reg_f.Y),
        "Y_b": (["q", "qd", "qrd", "qrdd", "p"], [q, qd, qrd, qrdd, p], base.Y_b),
        "theta": (["p"], [p], sp.Matrix(reg.theta_expr)),
        "theta_friction": (["p"], [p], sp.Matrix(reg_f.theta_expr)),
        "theta_b": (["p"], [p], theta_b),
        "fk": (["q", "p"], [q, p], dyn.fk),
        "J": (["q", "p"], [q, p], dyn.J),
        "Jdot": (["q", "qd", "p"], [q, qd, p], dyn.Jdot),
        "inverse_dynamics": (["q", "qd", "qdd", "p"], [q, qd, qdd, p], tau_id),
    }
    refs = {}
    for name, (names, groups, expr) in spec.items():
        flat_syms = [s for grp in groups for s in grp]
        f = batch_lambdify(flat_syms, expr)

        def ref(inputs, f=f, names=names):
            values = []
            for nm in names:
                a = np.asarray(inputs[nm], float)
                values += list(a.T) if a.ndim == 2 else list(a)
            return f(*values)
        refs[name] = ref

    H, C, G, D = (refs[k] for k in "HCGD")

    def forward_dynamics(inputs):
        # qdd = H^-1 (tau - (C + D) qd - G), solved in float64 from the lambdified matrices.
        Hq = H(inputs)
        rhs = (np.asarray(inputs["tau"])
               - np.einsum("nij,nj->ni", C(inputs) + D(inputs), np.asarray(inputs["qd"]))
               - G(inputs)[:, :, 0])
        return np.linalg.solve(Hq, rhs[..., None])
    refs["forward_dynamics"] = forward_dynamics
    return refs


# -- order: the long modules first ---------------------------------------------------------------
# `make test` runs `pytest -n auto --dist loadscope`: each module goes whole to one worker, in
# collection order, so a long module collected last (the top-level tests/test_*.py come after
# every folder) keeps one worker busy after the other has finished.  A module that marks itself
# `pytestmark = pytest.mark.long` (about 30 s of CPU or more in a clean-cache run) is scheduled
# before the rest; the order within each group is pytest's.
def pytest_configure(config):
    config.addinivalue_line("markers", "long: a module of 30 s of CPU or more, scheduled first under xdist")


def pytest_collection_modifyitems(session, config, items):
    items.sort(key=lambda item: item.get_closest_marker("long") is None)
