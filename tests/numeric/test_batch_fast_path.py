"""The batched fast path (derive/trigfree.py, the binding's sincos_block): for the short revolute
chains that have trig-free twins, F_batch evaluates sin/cos of a block of states at once and then
F_sc per state.  It must give F's numbers, on every function with a twin, across block borders,
with and without libmvec."""
from __future__ import annotations

import sysconfig

import numpy as np
import pytest

from rrarm.model import native as native_mod
from rrarm.model.generated import manifest
from rrarm.model.robot import Robot

TWINNED = ("H", "C", "G", "Y", "Y_friction", "Y_b", "fk", "J", "Jdot", "inverse_dynamics", "forward_dynamics")
N = 64 * 3 + 17            # three full sin/cos blocks and a partial one


def _args(robot, k, rng, count):
    q, qd, u, a = (rng.uniform(-3, 3, (count, robot.n)) for _ in range(4))
    return {"H": (q,), "C": (q, qd), "G": (q,), "Y": (q, qd, u, a), "Y_friction": (q, qd, u, a), "Y_b": (q, qd, u, a),
            "fk": (q,), "J": (q,), "Jdot": (q, qd), "inverse_dynamics": (q, qd, a), "forward_dynamics": (q, qd, u)}[k]


def test_short_revolute_chains_have_twins_and_the_others_do_not():
    for name in ("rr", "rr_standard"):
        info = manifest(name)
        assert all(f"{info['prefix']}{k}_sc" in info["functions"] for k in TWINNED), name
    for name in ("planar3", "rp"):
        info = manifest(name)
        assert not [f for f in info["functions"] if f.endswith("_sc")], name


@pytest.mark.parametrize("robot_name", ["rr", "rr_standard", "planar3", "rp"])
def test_batch_equals_single_calls(robot_name):
    robot = Robot.load(robot_name)
    rng = np.random.default_rng(11)
    for k in TWINNED:
        args = _args(robot, k, rng, N)
        batch = getattr(robot, k + "_batch")(*args)
        single = np.array([getattr(robot, k)(*(a[j] for a in args)) for j in range(N)])
        scale = np.maximum(np.max(np.abs(single), axis=tuple(range(1, single.ndim)), keepdims=True), 1.0)
        assert np.max(np.abs(batch - single) / scale) < 1e-13, (robot_name, k)


def test_the_twin_reads_sin_and_cos_in_the_right_order():
    """Broken variant: the twin called with s and c swapped gives other numbers -- so the batch
    test above would see a binding that mixed them up."""
    from rrarm.model.generated import load_function
    q = np.array([0.3, -1.2])
    p = Robot.load("rr").p
    H_sc = load_function("H_sc", "rr")
    good = np.array(H_sc(q, np.sin(q), np.cos(q), p))
    swapped = np.array(H_sc(q, np.cos(q), np.sin(q), p))
    np.testing.assert_allclose(good, Robot.load("rr").H(q), rtol=1e-14)
    assert np.max(np.abs(good - swapped)) > 1e-3


def test_the_plain_build_gives_the_same_numbers(tmp_path):
    """Without libmvec (another libc, another CPU) the binding is built with a plain sin/cos loop:
    the same batch results to rounding."""
    target = tmp_path / ("_rrarm_native_rr" + sysconfig.get_config_var("EXT_SUFFIX"))
    native_mod.compile_extension(target, "rr")             # CFLAGS only: no RRARM_USE_MVEC
    plain = native_mod._import_extension(target, "_rrarm_native_rr")
    robot = Robot.load("rr")
    rng = np.random.default_rng(3)
    q, qd, u, a = (rng.uniform(-3, 3, (N, 2)) for _ in range(4))
    np.testing.assert_allclose(plain.Y_batch(q, qd, u, a, robot.p), robot.Y_batch(q, qd, u, a), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(plain.forward_dynamics_batch(q, qd, u, robot.p), robot.forward_dynamics_batch(q, qd, u),
                               rtol=1e-13, atol=1e-12)


def test_mvec_is_used_where_available():
    import json
    from rrarm.model.native import extension_path, mvec_available
    Robot.load("rr").H_batch(np.zeros((2, 2)))
    record = json.loads((extension_path("rr").parent / "build.json").read_text())
    assert ("-lmvec" in record["command"]) == mvec_available(), record["command"]
