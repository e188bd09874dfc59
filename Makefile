# Two entry points (see README):
#   make run   set up .venv, design and check the thesis's examples, regenerate generated/, write report/
#   make test  set up .venv (with the docs extra) and Chromium, and run the test suite (what CI runs, via .ci/run)
# and make docs: build the documentation site into docs/_build/html, warnings as errors.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
EXAMPLES = $(sort $(filter-out examples/generated.toml,$(wildcard examples/*.toml)))

.PHONY: run test bench notebooks setup setup-docs setup-system docs clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@

setup: $(BIN)/.installed

# The docs extra: Sphinx, myst-nb, MathJax, Playwright (tests/docs/ builds the site).
$(BIN)/.docs-installed: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet -e ".[test,docs]"
	touch $@

setup-docs: $(BIN)/.docs-installed

# Debian's Chromium for the browser test of the site (tests/docs/test_site.py): installed
# with apt-get when /usr/bin/chromium is missing and we are root (as CI is).
CHROMIUM ?= /usr/bin/chromium
setup-system:
	@if [ ! -x $(CHROMIUM) ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium fonts-dejavu-core; \
	  else \
	    echo "make: $(CHROMIUM) is missing; install Debian's chromium (apt-get install chromium) as root" >&2; exit 1; \
	  fi; \
	fi

run: setup
	@for f in $(EXAMPLES); do \
	  echo "== $$f"; \
	  $(BIN)/symdesign design $$f || exit $$?; \
	  $(BIN)/symdesign check $$f || exit $$?; \
	done
	$(BIN)/symdesign regenerate
	$(BIN)/symdesign report --out report

test: setup-docs setup-system
	$(BIN)/python -m pytest

docs: setup-docs
	$(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html

notebooks: setup-docs
	$(BIN)/python -m pytest -q tests/test_notebooks.py

bench: setup
	$(BIN)/python benchmarks/bench_design.py
	$(BIN)/python benchmarks/bench_codegen.py
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/bench_startup.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis report docs/_build docs/api docs/reference
