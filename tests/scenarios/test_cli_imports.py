"""What `rrarm-sim SCENARIO --no-figures` imports, in a fresh process: the run and its certificate
check need NumPy, CasADi, pydantic and rich, not the plotting and linear-systems stacks (python-
control with SciPy's signal and stats packages and matplotlib cost about two seconds of start-up;
docs/design.md §5).  A hybrid scenario's hyperstability check does use python-control, so it is
not in the list."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("control", "matplotlib", "pandas", "sympy", "cvxpy", "mujoco")

PROBE = r"""
import json, sys
from rrarm.cli.sim import main
code = main([sys.argv[1], "--no-figures", "--no-progress", "--t-final", "0.5", "--out", sys.argv[2]])
print(json.dumps({"code": code, "heavy": sorted({m.split(".")[0] for m in sys.modules} & set(sys.argv[3:]))}))
"""


@pytest.mark.parametrize("name", ["mrac", "computed_torque", "adaptive", "pd", "pid", "opspace", "force"])
def test_no_figures_run_leaves_the_heavy_stacks_unimported(name, tmp_path):
    proc = subprocess.run([sys.executable, "-c", PROBE, str(ROOT / "scenarios" / f"{name}.yaml"), str(tmp_path / "out"),
                           *HEAVY], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got == {"code": 0, "heavy": []}, proc.stderr


FIGURES_PROBE = r"""
import json, sys
from pathlib import Path
from rrarm.cli.sim import main
code = main([sys.argv[1], "--no-progress", "--t-final", "0.5", "--out", sys.argv[2]])
print(json.dumps({"code": code, "matplotlib": "matplotlib" in sys.modules,
                  "pngs": sorted(p.name for p in Path(sys.argv[2]).glob("*.png"))}))
"""


def test_with_figures_the_command_itself_leaves_matplotlib_to_its_figure_worker(tmp_path):
    """The figures are drawn by a worker forked before the run (rrarm.analysis.figure_workers),
    which imports matplotlib while the run goes on: the command's own process never does."""
    proc = subprocess.run([sys.executable, "-c", FIGURES_PROBE, str(ROOT / "scenarios" / "pd.yaml"), str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["code"] == 0 and got["matplotlib"] is False, proc.stderr
    assert {"joint_angles.png", "torques.png"} <= set(got["pngs"])
