PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test test-fast bench notebooks docs clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/toolbox report --out out/report

# loadgroup: each test is its own work unit, handed out as the workers free up (so both stay busy
# to the end), except that tests sharing one expensive result (xdist_group) go to one worker
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q

# the unit tests only: everything not marked slow (the reproduction studies, long simulations, notebooks)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q -m "not slow"

bench: $(STAMP)
	$(BIN)/python -m benchmarks

$(VENV)/.notebooks: $(STAMP)
	$(BIN)/python -m pip install -e '.[notebooks]'
	touch $@

notebooks: $(VENV)/.notebooks
	$(BIN)/jupyter lab notebooks/

# warnings are errors, as in tests/docs/test_sphinx_build.py (Sphinx, numpydoc and myst-nb are in the test extra);
# TOOLBOX_DOCS_EXECUTE=1 make docs executes the notebooks for their outputs (see docs/conf.py)
docs: $(STAMP)
	$(BIN)/python -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis docs/_build docs/_generated
