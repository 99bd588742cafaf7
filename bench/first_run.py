"""Time to a first result on a new robot (empty compile cache) and per-step time, before and after the compile architecture.

Per robot -- rr, planar3, puma560 (shipped) and a 7-joint URDF (example-robot-data's Franka panda,
derived with ``rrarm-derive`` first) -- and per code version -- this checkout ("after") and the
commit BASELINE ("before": ``git archive`` of it, run from its own folder with PYTHONPATH there,
on its own generated robots), each in fresh processes with an empty XDG_CACHE_HOME:

- first run: ``rrarm-sim FIRST --no-figures`` on the empty cache (wall time of the command; for the
  URDF robot ``rrarm-derive URDF --tip LINK`` before it, timed apart and in the total);
- new structure: then ``rrarm-sim SECOND`` -- another controller on the robot already compiled;
- warm: ``rrarm-sim FIRST`` again (everything cached);
- per step: FIRST's first controller, its compiled chunk (M samples of k RK4 steps) called through
  ``rrarm.sim.closed_loop.buffered`` in a fresh process of each version, medians of 15 chunks,
  the two versions' processes alternated ``repeats`` times (medians of their medians).

The machine is shared: the 1-minute load average is printed with each table; user CPU seconds of
the commands (their own and their compilers') are printed beside the wall times.
"""
from __future__ import annotations

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ._common import ROOT, Section, fmt_ratio, fmt_s, markdown_table

ORDER = 40
BASELINE = "447c17cfcf808d4fa488b507745b72750355fe3e"     # the last commit with loops inlining the dynamics
PANDA_TIP = "panda_link8"

# (robot, first scenario, its first controller's label, second scenario)
CASES = (("rr", "adaptive", "controller", "computed_torque"),
         ("planar3", "planar3_adaptive", "controller", "planar3_mrac"),
         ("puma560", "puma560_adaptive", "adaptive", "puma560_mrac"))

PANDA_FIRST = """name: panda_adaptive
description: Slotine-Li adaptive tracking on the Franka panda of example-robot-data (bench/first_run.py)
robot: {urdf}
plant:
  type: arm
reference:
  type: sinusoid
  amplitude: [0.4, 0.3, 0.4, 0.3, 0.4, 0.3, 0.4]
  omega: [1.2, 1.5, 1.8, 2.1, 2.4, 2.7, 3.0]
controller:
  type: adaptive
  K_D: [20.0, 20.0, 10.0, 10.0, 2.0, 2.0, 1.0]
  lam: 5.0
  Gamma: 0.1
simulation:
  t_final: 10.0
  dt: 0.001
"""
PANDA_SECOND = """name: panda_computed_torque
description: computed torque on the Franka panda of example-robot-data (bench/first_run.py)
robot: {urdf}
plant:
  type: arm
reference:
  type: sinusoid
  amplitude: [0.4, 0.3, 0.4, 0.3, 0.4, 0.3, 0.4]
  omega: [1.2, 1.5, 1.8, 2.1, 2.4, 2.7, 3.0]
controller:
  type: computed_torque
  K_P: 400.0
  K_D: 40.0
simulation:
  t_final: 10.0
  dt: 0.001
"""

PER_STEP = r"""
import json, statistics, sys, time
import numpy as np
import rrarm
from rrarm.sim.closed_loop import ClosedLoop, buffered
scenario = rrarm.load_scenario(sys.argv[1])
sim = scenario.simulation
k, n = round(sim.output_dt / sim.dt), round(sim.t_final / sim.output_dt)
controller = scenario.build_controllers()[sys.argv[2]]
loop = ClosedLoop(scenario.build_plant(), controller, scenario.reference.build(), dt=sim.dt, steps_per_sample=k,
                  samples_per_chunk=min(500, n)).resolved()
chunk = buffered(loop.compiled().chunk)
z, w = np.ascontiguousarray(loop.initial()), np.ascontiguousarray(loop.w)
Z = np.empty((loop.samples_per_chunk, loop.nz))
chunk(z, w, Z)
times = []
for _ in range(15):
    t0 = time.perf_counter()
    chunk(z, w, Z)
    times.append(time.perf_counter() - t0)
print(json.dumps({"ns_per_step": statistics.median(times) / (loop.samples_per_chunk * k) * 1e9,
                  "end": Z[-1, :loop.nx].tolist()}))
"""


def add_arguments(group) -> None:
    group.add_argument("--fr-baseline", default=BASELINE, help=f"the 'before' commit (default {BASELINE[:10]})")
    group.add_argument("--fr-robots", default=None, help="comma-separated subset of rr,planar3,puma560,panda")


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


class Version:
    """One code version: how to run its rrarm-sim, rrarm-derive and Python, from which folder."""

    def __init__(self, name: str, folder: Path, env_path: str | None):
        self.name, self.folder, self.env_path = name, folder, env_path

    def env(self, cache: Path) -> dict:
        env = dict(os.environ, XDG_CACHE_HOME=str(cache))
        env.pop("RRARM_NO_COMPILE", None)
        if self.env_path is None:
            env.pop("PYTHONPATH", None)
        else:
            env["PYTHONPATH"] = self.env_path
        return env

    def python(self, code: str, *args) -> list[str]:
        return [sys.executable, "-c", code, *map(str, args)]

    def sim(self, scenario: Path, out: Path) -> list[str]:
        return self.python("import sys; from rrarm.cli.sim import main; sys.exit(main())", scenario, "--no-figures",
                           "--no-progress", "--out", out)

    def derive(self, urdf: Path) -> list[str]:
        return self.python("import sys; from derive.cli import main; sys.exit(main())", urdf, "--tip", PANDA_TIP)


def _timed(cmd: list[str], env: dict, cwd: Path) -> tuple[float, float]:
    """(wall s, user CPU s of the command and its children) of one command (which must succeed)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd[-6:]))} exited {proc.returncode}: {proc.stderr.strip()[-400:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _baseline(rev: str, tmp: Path) -> tuple[Version | None, str]:
    folder = tmp / "baseline"
    folder.mkdir()
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
        # Its own shipped robots (rrarm.generated is this checkout's generated/ in an editable install):
        # a package folder inside its rrarm is found first.
        (folder / "rrarm" / "generated").symlink_to("../generated")
    except (OSError, subprocess.CalledProcessError) as exc:
        return None, f"the baseline {rev[:10]} could not be checked out ({exc})"
    return Version("before", folder, str(folder)), ""


def _panda_urdf() -> Path | None:
    import glob
    found = glob.glob(os.path.join(sys.prefix, "lib", "python3*", "site-packages", "cmeel.prefix", "share",
                                   "example-robot-data", "robots", "panda_description", "urdf", "panda.urdf"))
    return Path(found[0]) if found else None


def _cases(tmp: Path, only) -> tuple[list, list[str]]:
    """[(robot, first path, label, second path, urdf or None)], notes."""
    cases, notes = [], []
    for robot, first, label, second in CASES:
        cases.append((robot, ROOT / "scenarios" / f"{first}.yaml", label, ROOT / "scenarios" / f"{second}.yaml", None))
    urdf = _panda_urdf()
    if urdf is None:
        notes.append("panda: example-robot-data is not installed (pip install '.[bench]')")
    else:
        for name, text in (("panda_first.yaml", PANDA_FIRST), ("panda_second.yaml", PANDA_SECOND)):
            (tmp / name).write_text(text.format(urdf=urdf))
        cases.append(("panda", tmp / "panda_first.yaml", "controller", tmp / "panda_second.yaml", urdf))
    if only:
        cases = [c for c in cases if c[0] in only]
    return cases, notes


def _per_step(version: Version, cache: Path, scenario: Path, label: str) -> dict:
    proc = subprocess.run(version.python(PER_STEP, scenario, label), env=version.env(cache), cwd=version.folder,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"per-step run failed: {proc.stderr.strip()[-400:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run(args):
    repeats = 1 if args.quick else min(args.repeats, 3)
    only = set(args.fr_robots.split(",")) if args.fr_robots else None
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-first-") as tmp:
        tmp = Path(tmp)
        after = Version("after", ROOT, None)
        before, why = _baseline(args.fr_baseline, tmp)
        versions = [v for v in (before, after) if v is not None]
        cases, notes = _cases(tmp, only)
        if before is None:
            notes.append(why)
        load0 = _load()
        T: dict = {}          # (version, robot, what) -> [(wall, cpu)]
        C_SIZE: dict = {}     # (version, robot) -> bytes of the first run's largest closed-loop C
        caches: dict = {}
        for rep in range(repeats):
            for robot, first, label, second, urdf in cases:
                for v in versions:
                    cache = tmp / f"cache-{v.name}-{robot}-{rep}"
                    caches[v.name, robot] = cache
                    out = tmp / "out"
                    env = v.env(cache)
                    steps = []
                    if urdf is not None:
                        steps.append(("derive", v.derive(urdf)))
                    steps += [("first", v.sim(first, out)), ("second", v.sim(second, out)), ("warm", v.sim(first, out))]
                    for what, cmd in steps:
                        T.setdefault((v.name, robot, what), []).append(_timed(cmd, env, v.folder))
                        shutil.rmtree(out, ignore_errors=True)
                        if what == "first":     # the largest loop C the first run compiled
                            sizes = [p.stat().st_size for p in (cache / "rrarm" / "closed_loop").glob("*/*.c")]
                            C_SIZE[v.name, robot] = max(sizes, default=0)
        load1 = _load()
        # per step: the versions' processes alternated, on their warm caches
        P: dict = {}
        ends: dict = {}
        for _ in range(repeats):
            for robot, first, label, second, urdf in cases:
                for v in versions:
                    res = _per_step(v, caches[v.name, robot], first, label)
                    P.setdefault((v.name, robot), []).append(res["ns_per_step"])
                    ends[v.name, robot] = res["end"]

        def med(key, k=0):
            xs = T.get(key)
            return statistics.median(x[k] for x in xs) if xs else None

        rows = []
        for robot, first, label, second, urdf in cases:
            row = [robot]
            for what in ("first", "second", "warm"):
                for v in ("before", "after"):
                    wall = med((v, robot, what))
                    if what == "first" and urdf is not None and wall is not None:
                        wall += med((v, robot, "derive"))
                    row.append(fmt_s(wall))
            rows.append(row)
        header = ["robot", "first run before s", "first run after s", "new structure before s",
                  "new structure after s", "warm before s", "warm after s"]
        first_names = {c[0]: c[1].name for c in cases}
        note = [f"Median of {repeats} repetition(s); wall time of each command in a fresh process; each repetition "
                "a fresh XDG_CACHE_HOME per robot and version.  'first run': `rrarm-sim FIRST --no-figures` on the "
                "empty cache (panda: plus `rrarm-derive panda.urdf --tip panda_link8` before it: "
                + ", ".join(f"{v} {fmt_s(med((v, 'panda', 'derive')))} s" for v in ("before", "after")
                            if med((v, "panda", "derive")) is not None)
                + "); 'new structure': then `rrarm-sim SECOND` (another controller, the robot compiled); 'warm': FIRST "
                "again.",
                "FIRST / SECOND: " + "; ".join(f"{c[0]}: {c[1].name} / {c[3].name}" for c in cases)
                + " (panda's: a Slotine-Li and a computed-torque scenario written by bench/first_run.py, 10 s).",
                f"before: {args.fr_baseline[:10]} (loops inline the dynamics; one library of all of a robot's "
                "functions at its first Robot.load); after: this checkout.",
                "The first run's largest closed-loop C, before / after: "
                + "; ".join(f"{c[0]} {C_SIZE.get(('before', c[0]), 0) / 1e6:.2f} / {C_SIZE.get(('after', c[0]), 0) / 1e6:.2f} MB"
                            for c in cases) + ".",
                "User CPU s (the command and its compilers), first run before / after: "
                + "; ".join(f"{c[0]} {fmt_s(med(('before', c[0], 'first'), 1))} / {fmt_s(med(('after', c[0], 'first'), 1))}"
                            for c in cases) + ".",
                f"1-min load average {load0} at the start, {load1} after these runs (2 cores shared)."] + notes
        yield Section("Time to a first result, empty compile cache (s)", markdown_table(header, rows), note)

        prow = []
        for robot, first, label, second, urdf in cases:
            b, a = (statistics.median(P[(v, robot)]) if (v, robot) in P else None for v in ("before", "after"))
            diff = None
            if ("before", robot) in ends and ("after", robot) in ends:
                import numpy as np
                diff = float(np.max(np.abs(np.array(ends["before", robot]) - np.array(ends["after", robot]))))
            prow.append([robot, first_names[robot], f"{b:,.0f}" if b else "—", f"{a:,.0f}" if a else "—",
                         fmt_ratio(a, b), "—" if diff is None else f"{diff:.1e}"])
        yield Section("Per RK4 step, the compiled chunk (ns)",
                      markdown_table(["robot", "scenario", "before ns/step", "after ns/step", "after / before",
                                      "max abs diff of the end state"], prow),
                      [f"FIRST's first controller; median of 15 chunk calls in a process, median over {repeats} "
                       "process(es) per version, the versions alternated; the same states and numbers in both "
                       "(the last column: the state after one chunk, before vs after).  The panda is derived from "
                       "its URDF by each version's own rrarm-derive: before merging locked subtrees, the "
                       "fingers' 0.03 kg was left out of link 7 (m7 1.4655 against 1.4955 kg), so its end "
                       "states differ by that model, not by the loop.",
                       f"1-min load average {_load()} after."])
