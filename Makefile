# ssk — top-level tasks. `make demo` and `make test` work on a fresh machine with Python >= 3.10 and make.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
SSK    := $(BIN)/ssk
OUT    ?= out
STAMP  := $(VENV)/.ssk-installed

.PHONY: install test check demo bench golden clean examples

install: $(STAMP)

# the bytecode of the installed packages compiled on every core (pip compiles them one by one:
# 48 -> 39 s for the whole install on 2 cores)
$(STAMP): pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q --no-compile -e '.[test]'
	$(BIN)/python -m compileall -q -j 0 $(VENV)/lib > /dev/null || true   # a file no Python parses is skipped, as pip does
	touch $(STAMP)

# the whole suite on every logical core (pytest-xdist; 2 workers on a 2-core CI machine): tests are
# dealt out in two halves in file order and an idle worker takes over half of the other's
# remaining tests (worksteal), so both end within about the longest test of each other; a file
# split that way builds its module fixtures on both workers. The 25 slowest tests are named at
# the end; the lint first. Bytecode is written (__pycache__, ignored by git) even where the
# environment says PYTHONDONTWRITEBYTECODE: else each worker rewrites every test module's asserts
# again (half of the 10 s of CPU collection takes) and each ssk subprocess compiles ssk_cli
TESTENV := PYTHONDONTWRITEBYTECODE=
test: install
	$(BIN)/ruff check .
	$(TESTENV) $(BIN)/python -m pytest -q -n logical --dist worksteal --durations=25 tests

# the inner loop, a few minutes: the lint and the unit tests not marked slow
check: install
	$(BIN)/ruff check .
	$(TESTENV) $(BIN)/python -m pytest -q -n logical --dist worksteal -m "not slow" tests/unit

demo: install
	$(BIN)/python examples/demo.py --out $(OUT)

bench: install
	$(BIN)/python benchmarks/run.py --output benchmarks/RESULTS.md

golden: install
	$(BIN)/python tests/golden/make_golden.py

examples: install
	$(MAKE) -C examples SSK=$(abspath $(SSK))

clean:
	rm -rf $(OUT) build *.egg-info .pytest_cache
