"""Operational-space and force control on the one compiled loop per structure (docs/design.md §5):
runs that differ only in numbers -- the task-space gains, theta_hat(0), the singularity damping,
phi_d, the desired orientation of the pose, the controller's k_e and wall_x, the circle's and the
force profile's numbers -- set up no new loop (rrarm.sim.loop_cache.build_count()), and each gives
what the loop with its numbers baked in gives.  On rr, planar3 and the PUMA 560's pose (opspace),
on the wall and on the mass-spring (force), and the force profile's levels, times and periods.
The PUMA 560's loop runs uncompiled (CasADi's evaluation; its C takes some 20 s to compile): the
structure, not the compiler, is what is tested."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.sim import loop_cache
from rrarm.sim.references import ForceRamp, ForceSine, ForceStep
from rrarm.sim.simulate import simulate

ROOT = Path(__file__).resolve().parents[2]
T = 0.2                  # short horizons: the claims are about structure, not about long runs


def parts(name: str):
    """plant, controller, reference, dt of a scenario; a force profile's first step moved to 0.05 s
    (inside the short horizon: before it nothing pushes, and the force law's numbers act on nothing)."""
    s = rrarm.load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    (c,) = s.build_controllers().values()
    ref = s.build_reference()
    if getattr(ref, "segments", None) and isinstance(ref.segments[0], ForceStep):
        ref = profile(ref, {0: {"time": 0.05}})
    return s.build_plant(), c, ref, s.simulation.dt


def replace(obj, **changes):
    return dataclasses.replace(obj, **changes)


def profile(ref, segments=None, **changes):
    """The force profile with its segments' numbers changed (segments: {index: fields}) and its own."""
    segments = segments or {}
    return replace(ref, segments=tuple(replace(seg, **segments.get(i, {})) for i, seg in enumerate(ref.segments)),
                   **changes)


def opspace_variants(c, ref):
    return {"K_D": (replace(c, K_D=1.5 * c.K_D), ref), "lam": (replace(c, lam=0.7 * c.lam), ref),
            "Gamma": (replace(c, Gamma=2.0 * c.Gamma), ref),
            "theta_hat0": (replace(c, theta_hat0=0.5 * np.asarray(c.robot.theta)), ref),   # half the truth
            "damping": (replace(c, damping=replace(c.damping, w0=1.0, mu_max=0.05)), ref),   # in the band
            "circle": (c, replace(ref, radius=0.8 * ref.radius, period=1.1 * ref.period))}


def variants(name: str, c, ref) -> dict:
    if name.startswith("opspace"):
        out = opspace_variants(c, ref)
        if c.phi_d is not None:
            out["phi_d"] = (replace(c, phi_d=c.phi_d + 0.05), ref)
        if c.orientation_d is not None:
            out = {k: out[k] for k in ("K_D",)}         # the PUMA's uncompiled runs are slow: the pose's own numbers
            out["orientation_d"] = (replace(c, orientation_d=tuple(np.asarray(c.orientation_d) + 0.02)), ref)
        return out
    out = {"K_D": (replace(c, K_D=1.5 * c.K_D), ref), "Gamma": (replace(c, Gamma=2.0 * c.Gamma), ref)}
    if c.k_e is not None:
        out["k_e"] = (replace(c, k_e=1.1 * c.k_e), ref)
    if c.wall_x is not None:
        out["wall_x"] = (replace(c, wall_x=c.wall_x - 0.005), ref)
        out["profile"] = (c, profile(ref, {0: {"time": 0.1, "value": 12.0}}))
        out["y_d"] = (c, replace(ref, y_d=ref.y_d + 0.01))
    return out


CASES = {"opspace": True, "opspace_planar3": True, "opspace_puma560": False, "force_wall": True,
         "force": True, "force_unknown_stiffness": True}       # name: compiled
HORIZON = {"opspace_puma560": 0.05}


@pytest.mark.parametrize("name", CASES)
def test_new_numbers_share_the_loop_and_equal_the_baked_loop(name):
    plant, c, ref, dt = parts(name)
    compiled = CASES[name]
    horizon = HORIZON.get(name, T)
    run = lambda ci, ri, **kw: simulate(plant, ci, ri, t_final=horizon, dt=dt, compiled=compiled, **kw)  # noqa: E731
    base = run(c, ref)
    loops, graphs = loop_cache.build_count(), loop_cache.stats()["graphs"]
    shared = {label: run(ci, ri) for label, (ci, ri) in variants(name, c, ref).items()}
    assert loop_cache.build_count() == loops, "a run that changed only numbers set up a new loop"
    assert loop_cache.stats()["graphs"] == graphs, "a run that changed only numbers built an expression graph"
    for label, (ci, ri) in variants(name, c, ref).items():
        r = shared[label]
        assert not (np.array_equal(r.q, base.q) and np.array_equal(r.xc, base.xc)), f"{label} changed nothing"
        baked = simulate(plant, ci, ri, t_final=horizon, dt=dt, compiled=False, parametric=False)
        for key in ("q", "qd", "tau", "xc"):
            np.testing.assert_allclose(getattr(r, key), getattr(baked, key), rtol=1e-10, atol=1e-10,
                                       err_msg=f"{label}: {key}")
        for key in set(r.signals) | set(r.desired):
            a = r.signals.get(key, r.desired.get(key))
            b = baked.signals.get(key, baked.desired.get(key))
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10, equal_nan=True, err_msg=f"{label}: {key}")


def test_twenty_damping_gains_one_build():
    """The README's promise for a sweep of K_D on opspace: 20 values, one loop set up."""
    plant, c, ref, dt = parts("opspace")
    simulate(plant, c, ref, t_final=0.05, dt=dt)
    loops = loop_cache.build_count()
    finals = {simulate(plant, replace(c, K_D=k * np.eye(2)), ref, t_final=0.05, dt=dt).q[-1, 0]
              for k in np.linspace(50.0, 400.0, 20)}
    assert loop_cache.build_count() == loops and len(finals) == 20


def test_the_force_profile_numbers_are_inputs():
    """Levels, times, ramp ends and a sine's amplitude and period of the force profile (on the
    mass-spring) share the loop, and each gives the baked loop's run."""
    plant, c, ref, dt = parts("force")
    assert [type(s) for s in ref.segments] == [ForceStep, ForceRamp, ForceStep, ForceSine]
    horizon = 1.0                                  # covers the changed times below
    changed = {"initial": profile(ref, initial=2.0),
               "step": profile(ref, {0: {"time": 0.1, "value": 12.0}}),
               "ramp": profile(ref, {0: {"time": 0.05}, 1: {"start": 0.2, "end": 0.6, "value": 25.0}}),
               "sine": profile(ref, {0: {"time": 0.05}, 1: {"start": 0.1, "end": 0.2}, 2: {"time": 0.3},
                                     3: {"start": 0.4, "end": 0.9, "amplitude": 4.0, "period": 0.25}})}
    simulate(plant, c, ref, t_final=horizon, dt=dt)
    loops = loop_cache.build_count()
    runs = {k: simulate(plant, c, r, t_final=horizon, dt=dt) for k, r in changed.items()}
    assert loop_cache.build_count() == loops
    for k, r in changed.items():
        baked = simulate(plant, c, r, t_final=horizon, dt=dt, compiled=False, parametric=False)
        np.testing.assert_allclose(runs[k].desired["f_d"], baked.desired["f_d"], rtol=1e-12, atol=1e-12, err_msg=k)
        np.testing.assert_allclose(runs[k].q, baked.q, rtol=1e-10, atol=1e-12, err_msg=k)
    assert len({float(r.desired["f_d"][-1]) for r in runs.values()}) == len(runs)
