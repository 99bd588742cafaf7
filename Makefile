# Two commands on a fresh machine:  `make sim` (run the main job)  and  `make test`.
# Everything is installed from this project's own files into .venv.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install sim test derive check-generated bench clean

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

test: $(STAMP)
	$(PY) -m pytest -q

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

clean:
	rm -rf $(VENV) runs .pytest_cache
