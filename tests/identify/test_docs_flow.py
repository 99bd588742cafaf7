"""The commands of docs/identification.md (and the README's identification block), run as
written: the planar3 flow (design, rrarm-sim, identify, rrarm-derive, the adaptive scenario) here,
the panda measured by MuJoCo in test_docs_flow_panda.py (a module of its own, so that the two long
flows can run side by side), each block of lines in an empty folder with the environment's
commands first on the PATH."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "identification.md"


def blocks(marker: str, lang: str, doc: Path = DOC) -> list[str]:
    text = doc.read_text()
    return re.findall(rf"<!-- {re.escape(marker)} -->\n```{lang}\n(.*?)```", text, re.S)


def run_lines(lines: str, cwd: Path) -> None:
    """Each line in bash in `cwd`, which holds `.venv` (this interpreter's), as the docs' commands expect."""
    if not (cwd / ".venv").exists():
        (cwd / ".venv").symlink_to(Path(sys.prefix))
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}", "MPLBACKEND": "Agg"}
    for line in lines.strip().splitlines():
        done = subprocess.run(line, shell=True, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, f"{line}\n{done.stderr[-2000:]}"


def test_the_doc_has_its_blocks():
    assert len(blocks("flow: planar3", "sh")) == 1 and len(blocks("flow: panda", "sh")) == 1
    assert len(blocks("file: measure.py", "python")) == 1 and len(blocks("python: after planar3", "python")) == 1


def test_planar3_flow(tmp_path):
    (flow,) = blocks("flow: planar3", "sh")
    run_lines(flow, tmp_path)
    assert (tmp_path / "runs" / "adaptive" / "metrics.json").is_file()
    (snippet,) = blocks("python: after planar3", "python")
    (tmp_path / "snippet.py").write_text(snippet)
    run_lines("python snippet.py", tmp_path)


def test_readme_flow_is_the_docs_flow():
    """The README shows the same commands, so test_planar3_flow runs them."""
    assert blocks("flow: readme identification", "sh", ROOT / "README.md") == blocks("flow: planar3", "sh")


if __name__ == "__main__":
    pytest.main([__file__])
