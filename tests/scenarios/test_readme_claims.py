"""README's "Comparison of VII.C" lines are rrarm-sim's claim check (rrarm.analysis.comparison.
paper_claims over compare()) of compare.yaml and compare_linear.yaml, word for word: run here to
220 s (the two switches at 200 s and 210 s and the window after them; the claims read nothing
later), so the README cannot say what the check does not."""
from __future__ import annotations

from pathlib import Path

import pytest

import rrarm
from rrarm.analysis.report import build_report

ROOT = Path(__file__).resolve().parents[2]
HORIZON = 220.0


def _line(claim: dict) -> str:
    verdict = "confirmed" if claim["confirmed"] else "not confirmed"
    return f"- {claim['claim']}: **{verdict}** — {claim['evidence']}"


@pytest.mark.parametrize("name", ["compare.yaml", "compare_linear.yaml"])
def test_the_readme_states_the_claim_check(name):
    scenario = rrarm.load_scenario(ROOT / "scenarios" / name).with_horizon(HORIZON)
    claims = build_report(scenario, rrarm.simulate(scenario))["paper_claims"]
    readme = (ROOT / "README.md").read_text()
    block = readme.split(f"  - `{name}`:\n", 1)[1].split("\n\n", 1)[0]
    assert [ln.strip() for ln in block.splitlines()] == [_line(c) for c in claims]
