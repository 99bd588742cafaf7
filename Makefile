# Two commands on a fresh machine:  `make sim` (run the main job)  and  `make test`.
# Everything is installed from this project's own files into .venv.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install sim test derive check-generated bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,bench]'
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

clean:
	rm -rf $(VENV) runs .pytest_cache
