# Two entry points (see README):
#   make run   set up .venv, design and check the thesis's examples, regenerate generated/, write report/
#   make test  set up .venv and run the test suite (what CI runs, via .ci/run)
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
EXAMPLES = $(sort $(filter-out examples/generated.toml,$(wildcard examples/*.toml)))

.PHONY: run test bench notebooks setup clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@

setup: $(BIN)/.installed

run: setup
	@for f in $(EXAMPLES); do \
	  echo "== $$f"; \
	  $(BIN)/symdesign design $$f || exit $$?; \
	  $(BIN)/symdesign check $$f || exit $$?; \
	done
	$(BIN)/symdesign regenerate
	$(BIN)/symdesign report --out report

test: setup
	$(BIN)/python -m pytest

notebooks: setup
	$(BIN)/python -m pytest -q tests/test_notebooks.py

bench: setup
	$(BIN)/python benchmarks/bench_design.py
	$(BIN)/python benchmarks/bench_codegen.py
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/bench_c2d.py
	$(BIN)/python benchmarks/bench_startup.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis report
