"""Every generated function, on every evaluation path, against the lambdified SymPy derivation:

    compiled extension (rrarm.model.native.native())     -- generated C through the buffer binding
    serialized fallback (SerializedFunctions)       -- the .casadi files behind the same interface
    the .casadi files loaded with casadi.Function.load and evaluated by CasADi itself

for the shipped robot 'rr' (generated/rr/, function prefix rrarm_rr_; the other robots are
checked against Pinocchio in test_robots_vs_pinocchio.py)

at >= 1000 seeded random states with random positive parameters (the batch forms share one p,
so the states come in blocks of STATES_PER_DRAW per parameter draw), relative error <= 1e-12.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from rrarm.model.generated import manifest, robot_folder

ROBOT, PREFIX = "rr", "rrarm_rr_"

EXPECTED_SIGNATURES = {
    "rrarm_rr_H": ["q", "p"],
    "rrarm_rr_C": ["q", "qd", "p"],
    "rrarm_rr_G": ["q", "p"],
    "rrarm_rr_D": ["p"],
    "rrarm_rr_Y": ["q", "qd", "qrd", "qrdd", "p"],              # eq. 22's Y ignores p (a standard Y uses L, g)
    "rrarm_rr_Y_friction": ["q", "qd", "qrd", "qrdd", "p"],
    "rrarm_rr_Y_b": ["q", "qd", "qrd", "qrdd", "p"],
    "rrarm_rr_theta": ["p"],
    "rrarm_rr_theta_friction": ["p"],
    "rrarm_rr_theta_b": ["p"],
    "rrarm_rr_fk": ["q", "p"],
    "rrarm_rr_J": ["q", "p"],
    "rrarm_rr_Jdot": ["q", "qd", "p"],
    "rrarm_rr_inverse_dynamics": ["q", "qd", "qdd", "p"],
    "rrarm_rr_forward_dynamics": ["q", "qd", "tau", "p"],
}
OUTPUT_SHAPES = {
    "H": (2, 2), "C": (2, 2), "G": (2, 1), "D": (2, 2), "Y": (2, 9), "Y_friction": (2, 11), "Y_b": (2, 5),
    "theta": (9, 1), "theta_friction": (11, 1), "theta_b": (5, 1), "fk": (2, 1), "J": (2, 2), "Jdot": (2, 2),
    "inverse_dynamics": (2, 1), "forward_dynamics": (2, 1),
}
NAMES = [k.removeprefix(PREFIX) for k in EXPECTED_SIGNATURES]
# The operational-space functions (eq. 13) are checked against SymPy in tests/numeric/test_opspace.py.
OPSPACE_FUNCTIONS = {"rrarm_rr_Mx", "rrarm_rr_Vx", "rrarm_rr_Gx", "rrarm_rr_Yx"}
# The task coordinates (derive/task.py) are checked in tests/numeric/test_task_space.py.
TASK_SIGNATURES = {"rrarm_rr_task_x": ["q", "p"], "rrarm_rr_task_J": ["q", "p"], "rrarm_rr_task_Jdot": ["q", "qd", "p"]}
TWINNED = {"H", "C", "G", "Y", "Y_friction", "Y_b", "fk", "J", "Jdot", "inverse_dynamics", "forward_dynamics"}
DRAWS, STATES_PER_DRAW = 40, 30          # 1200 states
RTOL = 1e-12
STATE_SCALE = {"q": 3.0, "qd": 3.0, "qrd": 3.0, "qrdd": 5.0, "qdd": 5.0, "tau": 20.0}


def test_generated_function_set_and_signatures():
    info = manifest(ROBOT)["functions"]
    # Trig-free twins F_sc(q, s, c, ...) of the batched path (derive/trigfree.py): the same inputs
    # with sin q and cos q after q (tests/numeric/test_batch_fast_path.py checks their values).
    twins = {f"{k}_sc" for k in EXPECTED_SIGNATURES if k.removeprefix(PREFIX) in TWINNED}
    assert sorted(set(info) - OPSPACE_FUNCTIONS - twins - set(TASK_SIGNATURES)) == sorted(EXPECTED_SIGNATURES), \
        f"generated functions: {sorted(info)}"
    for name, inputs in TASK_SIGNATURES.items():
        assert [i["name"] for i in info[name]["inputs"]] == inputs, name
    assert twins <= set(info)
    for twin in twins:
        got = [i["name"] for i in info[twin]["inputs"]]
        assert got == ["q", "s", "c", *EXPECTED_SIGNATURES[twin.removesuffix("_sc")][1:]], (twin, got)
    for name, inputs in EXPECTED_SIGNATURES.items():
        got = [i["name"] for i in info[name]["inputs"]]
        assert got == inputs, f"{name} inputs {got}, expected {inputs}"
        short = name.removeprefix(PREFIX)
        out = info[name]["outputs"]
        assert len(out) == 1 and tuple(out[0]["shape"]) == OUTPUT_SHAPES[short], f"{name} outputs {out}"
    assert manifest(ROBOT)["prefix"] == PREFIX
    assert manifest(ROBOT)["parameters"] == ["m1", "m2", "L1", "L2", "lc1", "lc2", "I1", "I2", "g", "d1", "d2"]


@pytest.mark.parametrize("name", NAMES)
def test_casadi_file_signature(name):
    f = ca.Function.load(str(robot_folder(ROBOT) / f"{PREFIX}{name}.casadi"))
    assert f.name() == f"{PREFIX}{name}"
    assert f.name_in() == EXPECTED_SIGNATURES[f"{PREFIX}{name}"]
    assert (f.size1_out(0), f.size2_out(0)) == OUTPUT_SHAPES[name]


# -- data -----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def data(helpers):
    """P: (DRAWS, 11) parameters; per input name a (DRAWS, STATES_PER_DRAW, 2) array of states."""
    rng = np.random.default_rng(20240611)
    P = np.stack([helpers.random_parameters(rng) for _ in range(DRAWS)])
    states = {k: rng.uniform(-s, s, (DRAWS, STATES_PER_DRAW, 2)) for k, s in STATE_SCALE.items()}
    return P, states


@pytest.fixture(scope="module")
def reference(data, sympy_reference):
    """name -> (DRAWS * STATES_PER_DRAW, rows, cols) from SymPy, each state with its own p."""
    P, states = data
    flat = {k: v.reshape(-1, 2) for k, v in states.items()}
    flat["p"] = np.repeat(P, STATES_PER_DRAW, axis=0)
    out = {}
    for name in NAMES:
        ins = EXPECTED_SIGNATURES[f"{PREFIX}{name}"]
        args = {k: flat[k] for k in ins if k in flat}
        if ins == ["p"]:                       # parameter-only: one value per draw
            args = {"p": P}
        out[name] = sympy_reference[name](args)
    return out


def _as_matrix(a, name):
    """(N, rows) or (N, rows, cols) -> (N, rows, cols), checking the documented output shape."""
    rows, cols = OUTPUT_SHAPES[name]
    a = np.asarray(a, float)
    expected = (a.shape[0], rows) if cols == 1 else (a.shape[0], rows, cols)
    assert a.shape == expected, f"{name}: output shape {a.shape}, expected {expected}"
    return a.reshape(a.shape[0], rows, cols)


def evaluate_runtime(fns, name, data):
    """All states through a runtime backend's batch form (one call per parameter draw)."""
    P, states = data
    ins = EXPECTED_SIGNATURES[f"{PREFIX}{name}"]
    batch = getattr(fns, f"{name}_batch")
    single = getattr(fns, name)
    if ins == ["p"]:
        return _as_matrix(np.stack([single(p) for p in P]), name)
    blocks = [batch(*[(P[k] if i == "p" else states[i][k]) for i in ins]) for k in range(DRAWS)]
    return _as_matrix(np.concatenate(blocks), name)


def evaluate_casadi_file(name, data):
    """The .casadi file through CasADi's own evaluation, all states in one mapped call."""
    P, states = data
    f = ca.Function.load(str(robot_folder(ROBOT) / f"{PREFIX}{name}.casadi"))
    ins = EXPECTED_SIGNATURES[f"{PREFIX}{name}"]
    if ins == ["p"]:
        cols = [P.T]
        n = DRAWS
    else:
        n = DRAWS * STATES_PER_DRAW
        cols = [np.repeat(P, STATES_PER_DRAW, axis=0).T if i == "p" else states[i].reshape(-1, 2).T for i in ins]
    res = np.asarray(f.map(n)(*cols))                   # (rows, n * cols): one block of columns per state
    rows, c = OUTPUT_SHAPES[name]
    return np.stack(np.split(res, n, axis=1))           # (n, rows, cols)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("path", ["compiled", "serialized", "casadi_file"])
def test_generated_equals_sympy(request, reference, data, helpers, name, path):
    if path == "casadi_file":
        got = evaluate_casadi_file(name, data)
    else:
        got = evaluate_runtime(request.getfixturevalue(path), name, data)
    ref = reference[name]
    assert got.shape[0] >= (DRAWS if EXPECTED_SIGNATURES[f"{PREFIX}{name}"] == ["p"] else 1000)
    err = helpers.relative_error(got, ref)
    assert err <= RTOL, f"{path} {PREFIX}{name}: relative error {err:.3g} against SymPy (tolerance {RTOL:g})"


@pytest.mark.parametrize("name", ["D", "theta", "theta_friction", "theta_b"])
@pytest.mark.parametrize("path", ["compiled", "serialized"])
def test_parameter_functions_at_1000_draws(request, sympy_reference, helpers, name, path):
    """The parameter-only functions at 1000 parameter draws (one call each)."""
    fns = request.getfixturevalue(path)
    rng = np.random.default_rng(7)
    P = np.stack([helpers.random_parameters(rng) for _ in range(1000)])
    got = _as_matrix(np.stack([getattr(fns, name)(p) for p in P]), name)
    err = helpers.relative_error(got, sympy_reference[name]({"p": P}))
    assert err <= RTOL, f"{path} {PREFIX}{name}: relative error {err:.3g}"


@pytest.mark.parametrize("name", [n for n in NAMES if EXPECTED_SIGNATURES[f"{PREFIX}{n}"] != ["p"]])
def test_compiled_equals_casadi_evaluation(compiled, data, helpers, name):
    """CasADi's check_codegen pattern: the generated C agrees with CasADi's own evaluation of the
    same Function to rounding (-O3 without -ffast-math).  Functions with a trig-free twin are
    batched through it: the same quantity written with expanded angle sums (cos(q1+q2) as
    c1 c2 - s1 s2) and libmvec's sin/cos, equal to rounding of those terms, 1e-13 relative to the
    state's largest entry (measured up to 1.6e-14)."""
    got = evaluate_runtime(compiled, name, data)
    err = helpers.relative_error(got, evaluate_casadi_file(name, data))
    tol = 1e-13 if name in TWINNED else 1e-14
    assert err <= tol, f"compiled {PREFIX}{name} vs CasADi VM: relative error {err:.3g}"


@pytest.mark.parametrize("name", [n for n in NAMES if n in TWINNED])
def test_compiled_per_call_equals_casadi_evaluation(compiled, data, helpers, name):
    """The per-call path (no twin) stays within 1e-14 of CasADi's own evaluation."""
    P, states = data
    ins = EXPECTED_SIGNATURES[f"{PREFIX}{name}"]
    single = getattr(compiled, name)
    k = 0
    rows = [single(*[(P[k] if i == "p" else states[i][k][j]) for i in ins]) for j in range(len(states["q"][k]))]
    got = _as_matrix(np.stack(rows), name)
    ref = evaluate_casadi_file(name, data)[: len(rows)]
    assert helpers.relative_error(got, ref) <= 1e-14


def test_comparison_detects_a_perturbed_parameter(compiled, data, reference, helpers):
    """Broken variant: H evaluated with m2 off by one part in 1e9 is rejected at this tolerance."""
    P, states = data
    P_bad = P.copy()
    P_bad[:, 1] *= 1 + 1e-9
    got = _as_matrix(np.concatenate([compiled.H_batch(states["q"][k], P_bad[k]) for k in range(DRAWS)]), "H")
    assert helpers.relative_error(got, reference["H"]) > RTOL
