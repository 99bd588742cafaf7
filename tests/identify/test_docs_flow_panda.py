"""The panda flow of docs/identification.md, run as written: rrarm-derive on the panda's URDF, an
excitation design, its torques measured by MuJoCo (measure.py, the doc's script) and rrarm-identify
on them (test_docs_flow.py runs the planar3 flow and holds the helpers)."""
from __future__ import annotations

import json

import pytest

from tests.identify.mujoco_models import panda_urdf
from tests.identify.test_docs_flow import blocks, run_lines

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)


def test_panda_flow_measured_by_mujoco(tmp_path):
    panda_urdf(tmp_path / "panda.urdf")
    (script,) = blocks("file: measure.py", "python")
    (tmp_path / "measure.py").write_text(script)
    (flow,) = blocks("flow: panda", "sh")
    run_lines(flow, tmp_path)
    doc = json.loads((tmp_path / "runs" / "panda" / "parameters.json").read_text())
    assert all(link["physical"]["consistent"] for link in doc["links"])


