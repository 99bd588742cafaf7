# Two commands on a fresh machine:  `make sim` (run the main job)  and  `make test`.
# Everything is installed from this project's own files into .venv.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install sim test derive check-generated bench sweep-report clean

# rrarm.generated lives in generated/, so setuptools installs it through an import finder and says
# so in a 10-line notice ("Editable installation ... folders with the same name"); that notice, and
# only it, is silenced.  Packaging warnings are kept (tests/test_packaging.py: there are none).
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(PY) -m pip install --quiet -e '.[dev,bench]'
	touch $@

install: $(STAMP)

sim: $(STAMP)
	$(VENV)/bin/rrarm-sim scenarios/mrac.yaml

# On every core (pytest-xdist); a module's tests stay on one worker, so that its module-scoped
# fixtures (a derivation, a long run several tests look at) are computed once.  The compile cache
# is shared by the workers: each library is compiled once (rrarm.model.ccompile's build lock).
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadscope

derive: $(STAMP)
	$(PY) -m derive

# generated/ (every robot folder generated/<robot>/) must be what `make derive` writes from the
# current derive/ and robots/.  The check folder is emptied first: `python -m derive` never removes
# a robot folder, so one left from an earlier check would hide a robot removed from robots/.
check-generated: $(STAMP)
	rm -rf $(VENV)/generated-check
	$(PY) -m derive --out $(VENV)/generated-check >/dev/null
	diff -r --exclude=__pycache__ generated $(VENV)/generated-check

bench: $(STAMP)
	$(PY) -m bench

# The sweep numbers the README and docs/sweeps.md quote: run the shipped sweeps, keep their tables
# in docs/data/ (tests/sweep/test_docs_numbers.py checks the docs against them) and their figures in
# docs/figures/, and rewrite the docs' sweep-report blocks from the tables (rrarm.sweep.report).
sweep-report: $(STAMP)
	$(VENV)/bin/rrarm-sweep scenarios/sweep_payload.yaml --out runs/sweep_payload --no-progress
	$(VENV)/bin/rrarm-sweep scenarios/sweep_gains.yaml --out runs/sweep_gains --no-progress
	cp runs/sweep_payload/table.csv docs/data/sweep_payload.csv
	cp runs/sweep_gains/table.csv docs/data/sweep_gains.csv
	cp runs/sweep_payload/figures/distributions.png docs/figures/sweep_payload.png
	cp runs/sweep_payload/figures/binned.png docs/figures/sweep_payload_binned.png
	$(PY) -m rrarm.sweep.report README.md docs/sweeps.md

clean:
	rm -rf $(VENV) runs .pytest_cache
