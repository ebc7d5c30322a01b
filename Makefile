# Each target creates .venv when it is missing and installs what it needs.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
SPEC ?= specs/buck.yaml

.PHONY: demo test test-fast check bench docs install install-dask clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $@ $(VENV)/.installed

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test,dev]'
	touch $@ $(VENV)/.installed-test $(VENV)/.installed

install: $(VENV)/.installed

# `lpvtool batch --dask ADDRESS` needs Dask's distributed scheduler (the dask extra).
install-dask: $(VENV)/.installed
	$(BIN)/python -m pip install -q -e '.[dask]'

# The main job on the buck converter: the vertex gains, then the check, whose last
# line is the verdict with the numbers (γ asked, γ_min certified, the frozen bound).
# `check` exits 1 there (γ = 0.01 is proven impossible, see docs/examples.md): an honest
# answer, so only exit codes 2 (bad input) and 3 (inconclusive) fail the demo.
demo: install
	@mkdir -p build
	@$(BIN)/lpvtool design $(SPEC)
	@echo
	@$(BIN)/lpvtool check $(SPEC) -o build/demo-report.json; code=$$?; \
	  test $$code -le 1 || { echo "lpvtool check exited $$code" >&2; exit $$code; }

# The whole suite on both cores (pytest-xdist): each test file stays on one worker
# (--dist loadfile), so a module's fixtures run once; TEST_WORKERS=0 runs it serially.
TEST_WORKERS ?= 2
test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

# The edit loop: the unit, property, golden and cli folders of tests/, without the
# tests tests/conftest.py lists as slow (peers, scale and soundness run in `make test`);
# the other folders are not even collected.
test-fast: $(VENV)/.installed-test
	$(BIN)/python -m pytest -m "not slow" tests/unit tests/property tests/golden tests/cli

check: $(VENV)/.installed-dev
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/lint-imports

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/run.py

# docs/cli.md from every command's --help (tests/test_docs.py checks it is up to date).
docs: install
	$(BIN)/python docs/gen_cli.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
