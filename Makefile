# ssk — top-level tasks. `make demo` and `make test` work on a fresh machine with Python >= 3.10 and make.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
SSK    := $(BIN)/ssk
OUT    ?= out
STAMP  := $(VENV)/.ssk-installed

.PHONY: install test check demo bench golden clean examples

install: $(STAMP)

$(STAMP): pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

# the whole suite on every core (pytest-xdist; a test file stays on one worker, so its module
# fixtures are built once), the 25 slowest tests named at the end; the lint first
test: install
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n auto --dist loadfile --durations=25 tests

# the inner loop, a few minutes: the lint and the unit tests not marked slow
check: install
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m "not slow" tests/unit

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
