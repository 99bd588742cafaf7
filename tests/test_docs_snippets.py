"""Every command and snippet of README.md and docs/*.md runs as written.

The fenced blocks are read from the files: every block names its language (python, sh, yaml, text,
law), so no command hides in an untagged block.  The ```python blocks of one file run in order in one
interpreter (the venv's, a later block may use an earlier one's names); each command of a ```sh block
(a line, or a here-document with its lines) runs in bash, one after the other, and must exit 0.  They
run in a temporary folder that holds `.venv` (the venv of the tests, so `.venv/bin/rrarm-sim` is the
one installed) and a copy of `scenarios/`, with the venv's bin first on PATH; the sweep files of that
copy are shrunk (2 Monte-Carlo draws, 2 values per grid axis) so that the sweeps take seconds -- the
only change to what the docs run.  A command that appears twice runs once.  Commands that cannot run
here are listed in NOT_RUN with the reason; commands known to fail in KNOWN_FAILING (a listed command
that passes fails the test, so the list cannot go stale); long commands in LONG, which run in a
reduced form by default and as written with RRARM_DOCS_LONG=1.  A command must not call the system's
python or pip (write .venv/bin/python, .venv/bin/pip)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LANGUAGES = {"python", "sh", "yaml", "text", "law"}

# a substring of the command -> why it does not run in the test
NOT_RUN = {
    "make sim": "make sim installs the venv when pyproject.toml is newer and writes runs/mrac/ in the project "
                "folder; its command, rrarm-sim scenarios/mrac.yaml, is what the other commands exercise",
    "make test": "runs this test suite, of which this test is a part",
    "pip install -e '.[derive]'": "installs into the venv the tests run in; the derive extra's packages "
                               "(SymPy) is in `dev`, checked by test_the_derive_extra_is_installed",
    "--scheduler tcp://": "needs a Dask scheduler at that address",
    "make sweep-report": "runs both sweeps in full (minutes of CPU) and rewrites docs/; "
                         "tests/sweep/test_docs_numbers.py checks the blocks it writes against the committed tables",
}
# blocks after one of these markers are run by a test of their own, in the folder their flow needs
# (test_docs_flow.py; the panda's flow and its measure.py in test_docs_flow_panda.py)
OWN_TEST = {"<!-- flow: ": "tests/identify/test_docs_flow*.py", "<!-- file: ": "tests/identify/test_docs_flow*.py",
            "<!-- python: ": "tests/identify/test_docs_flow.py"}
# a substring of the command -> why it fails today (the test expects the failure, and fails once it passes)
KNOWN_FAILING: dict = {}
# a substring of the command -> (what is appended by default, why)
LONG = {
    "rrarm-sweep": ("--dry-run", "a sweep starts a Dask cluster and draws its figures (about 12 s of CPU each "
                                 "on 2 cores): by default --dry-run checks the file, its plan and the options"),
}
LONG_ENV = "RRARM_DOCS_LONG"
SYSTEM_TOOLS = re.compile(r"^(python3?|pip3?|pytest)(\s|$)")
TIMEOUT = 600


@dataclass(frozen=True)
class Block:
    path: Path
    line: int            # of the opening fence
    language: str
    text: str
    marker: str = ""     # the line before the opening fence

    @property
    def own_test(self) -> str | None:
        return next((test for m, test in OWN_TEST.items() if self.marker.startswith(m)), None)

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def fenced_blocks(path: Path) -> list[Block]:
    out, opening, body = [], None, []
    lines = path.read_text().splitlines()
    for k, line in enumerate(lines, 1):
        if line.startswith("```"):
            if opening is None:
                opening, body = (k, line[3:].split(" ", 1)[0].strip()), []
            else:
                out.append(Block(path, opening[0], opening[1], "\n".join(body) + "\n",
                                 lines[opening[0] - 2] if opening[0] > 1 else ""))
                opening = None
        elif opening is not None:
            body.append(line)
    assert opening is None, f"{path.name}:{opening[0]}: a fenced block is not closed"
    return out


BLOCKS = [b for path in DOCS for b in fenced_blocks(path)]


def commands(block: Block) -> list[str]:
    """The commands of an sh block: one per line, a here-document with its body and end marker."""
    out, lines = [], block.text.splitlines()
    k = 0
    while k < len(lines):
        line = lines[k]
        k += 1
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        heredoc = re.search(r"<<-?\s*'?(\w+)'?", line)
        if heredoc:
            end = lines.index(heredoc.group(1), k)
            line, k = "\n".join([line, *lines[k:end + 1]]), end + 1
        out.append(line)
    return out


def matching(table: dict, command: str) -> str | None:
    return next((key for key in table if key in command), None)


# -- the folder the snippets run in ---------------------------------------------------------------------------
def shrink_sweep(path: Path) -> None:
    """A sweep file with at most 2 draws and 2 values per grid axis (the sweep's structure unchanged)."""
    data = yaml.safe_load(path.read_text())
    if "monte_carlo" in data:
        data["monte_carlo"]["draws"] = min(data["monte_carlo"]["draws"], 2)
    for axis, values in (data.get("grid") or {}).items():
        data["grid"][axis] = values[:2] if isinstance(values, list) else \
            {k: [v[0], v[1], min(v[2], 2)] if k == "linspace" else v for k, v in values.items()}
    path.write_text(yaml.safe_dump(data, sort_keys=False))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    work = tmp_path_factory.mktemp("docs")
    (work / ".venv").symlink_to(Path(sys.prefix))
    shutil.copytree(ROOT / "scenarios", work / "scenarios")
    for sweep in (work / "scenarios").glob("sweep_*.yaml"):
        shrink_sweep(sweep)
    return work


def environment() -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.prefix) / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env.pop("PYTHONPATH", None)
    env["MPLBACKEND"] = "Agg"
    return env


# -- the checks -------------------------------------------------------------------------------------------------
def test_every_block_names_its_language():
    untagged = [f"{b.where} ({b.language or 'none'})" for b in BLOCKS if b.language not in LANGUAGES]
    assert untagged == [], f"fenced blocks without a known language ({', '.join(sorted(LANGUAGES))}): {untagged}"
    assert {b.language for b in BLOCKS} >= {"python", "sh"}


def test_commands_use_the_venv_tools():
    system = [f"{b.where}: {c}" for b in BLOCKS if b.language == "sh" for c in commands(b)
              if SYSTEM_TOOLS.match(c) and not matching(NOT_RUN, c)]
    assert system == [], f"the system's python/pip: write .venv/bin/... : {system}"


def test_the_lists_name_commands_that_exist():
    every = [c for b in BLOCKS if b.language == "sh" for c in commands(b)]
    for table in (NOT_RUN, KNOWN_FAILING, LONG):
        for key in table:
            assert any(key in c for c in every), f"{key!r} is listed but no documented command has it"


def test_the_derive_extra_is_installed():
    """What `.venv/bin/pip install '.[derive]'` would install, the venv has (the block is not run)."""
    import importlib.metadata as md
    import tomllib
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["derive"]
    for requirement in extra:
        name = re.split(r"[<>=!~ \[]", requirement, maxsplit=1)[0]
        md.version(name)                          # PackageNotFoundError if it is missing


def test_a_long_command_is_reduced(monkeypatch):
    monkeypatch.delenv(LONG_ENV, raising=False)
    assert as_run("rrarm-sweep s.yaml --resume   # after Ctrl-C") == "rrarm-sweep s.yaml --resume --dry-run"
    assert as_run("rrarm-sweep s.yaml --dry-run") == "rrarm-sweep s.yaml --dry-run"
    assert as_run("rrarm-sim s.yaml") == "rrarm-sim s.yaml"
    monkeypatch.setenv(LONG_ENV, "1")
    assert as_run("rrarm-sweep s.yaml") == "rrarm-sweep s.yaml"


def test_yaml_blocks_parse_and_a_sweep_file_plans(folder):
    """Every ```yaml block is YAML; one that is a sweep file (base: and metrics:) passes
    rrarm-sweep --dry-run beside the scenario files."""
    sweeps = 0
    for b in BLOCKS:
        if b.language != "yaml":
            continue
        data = yaml.safe_load(b.text)
        assert isinstance(data, dict), b.where
        if {"base", "metrics"} <= set(data):
            path = folder / "scenarios" / f"doc_{b.path.stem}_{b.line}.yaml"
            path.write_text(b.text)
            run = subprocess.run(["bash", "-c", f"rrarm-sweep {path.relative_to(folder)} --dry-run"], cwd=folder,
                                 env=environment(), capture_output=True, text=True, timeout=TIMEOUT)
            assert run.returncode == 0, f"{b.where}: {run.stderr[-1500:]}"
            sweeps += 1
    assert sweeps >= 1


def test_the_command_splitter():
    block = Block(ROOT / "README.md", 1, "sh", "a  # x\n\n# only a comment\ncat > f <<'EOF'\nx: 1\nEOF\nb\n")
    assert commands(block) == ["a  # x", "cat > f <<'EOF'\nx: 1\nEOF", "b"]


PYTHON_FILES = sorted({b.path for b in BLOCKS if b.language == "python" and not b.own_test})


@pytest.mark.parametrize("path", PYTHON_FILES, ids=[p.name for p in PYTHON_FILES])
def test_python_blocks_run(path, folder):
    blocks = [b for b in BLOCKS if b.path == path and b.language == "python" and not b.own_test]
    runner = "ns = {}\n" + "".join(
        f"exec(compile({b.text!r}, {b.where!r}, 'exec'), ns)\n" for b in blocks)
    run = subprocess.run([str(Path(sys.prefix) / "bin" / "python"), "-c", runner], cwd=folder, env=environment(),
                         capture_output=True, text=True, timeout=TIMEOUT)
    assert run.returncode == 0, f"{path.name}'s python blocks failed:\n{run.stderr[-3000:]}"


SH_BLOCKS = [b for b in BLOCKS if b.language == "sh" and not b.own_test]


def test_blocks_with_a_test_of_their_own_are_run_by_it():
    for b in BLOCKS:
        if b.own_test:
            name = b.marker.removeprefix("<!-- ").removesuffix(" -->")
            sources = " ".join(p.read_text() for p in ROOT.glob(b.own_test))
            assert f'"{name}"' in sources, f"{b.where}: {b.own_test} does not run {name!r}"


def as_run(command: str) -> str:
    """The command as the test runs it: a LONG one reduced unless RRARM_DOCS_LONG=1."""
    long = matching(LONG, command)
    if long is None or os.environ.get(LONG_ENV) == "1" or LONG[long][0] in command:
        return command
    return f"{command.split('#', 1)[0].rstrip()} {LONG[long][0]}"


@pytest.fixture(scope="module")
def done():
    """The commands that already ran (and passed) in the module's folder."""
    return set()


@pytest.mark.parametrize("block", SH_BLOCKS, ids=[b.where for b in SH_BLOCKS])
def test_sh_block_runs(block, folder, done):
    for command in commands(block):
        if matching(NOT_RUN, command) or as_run(command) in done:
            continue
        run = subprocess.run(["bash", "-c", as_run(command)], cwd=folder, env=environment(), capture_output=True,
                             text=True, timeout=TIMEOUT)
        known = matching(KNOWN_FAILING, command)
        if known:
            assert run.returncode != 0, f"{block.where}: {command!r} works now: remove it from KNOWN_FAILING"
            continue
        assert run.returncode == 0, (f"{block.where}: {as_run(command)!r} exited {run.returncode}:\n"
                                     f"{run.stdout[-1500:]}\n{run.stderr[-1500:]}")
        done.add(as_run(command))
