"""The compiled chunk of a closed loop is a C loop over its RK4 step functions
(rrarm.sim.chunk_driver), not CasADi's mapaccum: it must compute what CasADi's own evaluation of
the loop computes.

    compiled chunk == CasADi's VM evaluation of the mapaccum chunk, to the bit (states and logged
        signals, two chunks in a row; also with the signals not asked for)
    the first sample == classical RK4 written out in NumPy over CasADi's evaluation of the ODE
        (the step's merged subexpressions, ca.cse, change no bit)
    one RK4 step per sample (the driver's k = 1 branch) == CasADi's evaluation
    broken variant: a chunk of another number of steps per sample differs (the check can see it)
    the template is part of every closed loop's cache key (rrarm.sim.twin.code_digest)
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.sim import chunk_driver, twin
from rrarm.sim.closed_loop import ClosedLoop, buffered

ROOT = Path(__file__).resolve().parents[2]
M = 20                       # samples per chunk: 200 RK4 steps of dt = 1 ms


def scenario_loop(name: str, steps_per_sample: int = 10) -> ClosedLoop:
    sc = rrarm.load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    return ClosedLoop(sc.build_plant(), sc.build_controllers()["controller"], sc.reference.build(),
                      dt=sc.simulation.dt, steps_per_sample=steps_per_sample, samples_per_chunk=M)


@pytest.fixture(scope="module", params=["adaptive", "mrac"])
def loop(request):
    return scenario_loop(request.param)


def chunks(fns, loop, count: int = 2) -> tuple:
    """(Z, S) of `count` chunks in a row from loop's initial state, (count M, nz) and (count M, n_sig)."""
    Z, S, z = [], [], loop.initial()
    for _ in range(count):
        Zc, Sc = (np.array(v).T for v in fns.chunk(z, loop.w))
        Z.append(Zc)
        S.append(Sc)
        z = Zc[-1]
    return np.vstack(Z), np.vstack(S)


def test_compiled_chunk_equals_casadis_evaluation(loop):
    Zc, Sc = chunks(loop.compiled(), loop)
    Zv, Sv = chunks(loop.functions(), loop)
    assert np.abs(Zc[-1, : loop.nx] - loop.initial()[: loop.nx]).max() > 1e-3, "the state did not move"
    assert np.array_equal(Zc, Zv)
    assert np.array_equal(Sc, Sv)
    # Outputs not given are not written (the driver's own buffers): the states are the same.
    Z = np.empty((M, loop.nz))
    buffered(loop.compiled().chunk)(loop.initial(), np.ascontiguousarray(loop.w), Z)
    assert np.array_equal(Z, Zv[:M])


def test_first_sample_is_rk4_of_the_ode(loop):
    """Classical RK4 on xdot = f(x, t, p, w), f evaluated by CasADi's VM, the rest in NumPy in the
    loop's order of operations; t = n dt."""
    f = loop.ode
    h, nx = loop.dt, loop.nx
    z = loop.initial()
    x, n, p, w = z[:nx].copy(), z[nx], z[nx + 1:], loop.w

    def ode(x, t):
        return np.array(f(x, t, p, w)).ravel()

    for _ in range(loop.steps_per_sample):
        t = n * h
        k1 = ode(x, t)
        k2 = ode(x + h / 2 * k1, t + h / 2)
        k3 = ode(x + h / 2 * k2, t + h / 2)
        k4 = ode(x + h * k3, t + h)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        n += 1
    Zc, _ = chunks(loop.compiled(), loop, count=1)
    np.testing.assert_array_equal(Zc[0, :nx], x)
    assert Zc[0, nx] == n
    np.testing.assert_array_equal(Zc[0, nx + 1:], p)


def test_one_step_per_sample_and_a_broken_variant(loop):
    one = dataclasses.replace(loop, steps_per_sample=1)
    Zc, Sc = chunks(one.compiled(), one)
    Zv, Sv = chunks(one.functions(), one)
    assert np.array_equal(Zc, Zv) and np.array_equal(Sc, Sv)
    # broken variant: ten steps per sample are not one
    Z10, _ = chunks(loop.functions(), loop)
    assert np.abs(Zc[: M, : loop.nx] - Z10[: M, : loop.nx]).max() > 1e-6


def test_the_template_is_in_the_cache_key(monkeypatch):
    source = Path(chunk_driver.__file__)
    assert source.parent.name in twin.LAYERS and source.suffix == ".py"
    digest = twin.code_digest.__wrapped__          # once per process otherwise (lru_cache)
    before = digest()
    real = Path.read_bytes

    def edited(path):
        data = real(path)
        return data.replace(b"RRARM_K", b"RRARM_K1") if Path(path).name == source.name else data

    monkeypatch.setattr(Path, "read_bytes", edited)
    assert digest() != before
