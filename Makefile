# Two entry points (see README):
#   make run   set up .venv, design and check the thesis's examples, regenerate generated/, write report/
#   make test  set up .venv (with the docs extra) and Chromium, and run the test suite (what CI runs, via .ci/run)
# and make docs: build the documentation site into docs/_build/html, warnings as errors.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
EXAMPLES = $(sort $(filter-out examples/generated.toml,$(wildcard examples/*.toml)))

.PHONY: run test bench notebooks setup setup-arm-qemu setup-docs setup-chromium setup-system docs clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@

setup: $(BIN)/.installed setup-arm-qemu

# The emulated Cortex-M4 target's tools (tests/codegen/test_cortex_m4.py, docs/embedded.md):
# the Arm cross-compiler, newlib for it, and QEMU.  Installed with apt-get when missing and
# we are root (as CI is); otherwise the missing packages are named.
ARM_QEMU_TOOLS = arm-none-eabi-gcc qemu-system-arm
ARM_QEMU_PACKAGES = gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
setup-arm-qemu:
	@missing=""; for t in $(ARM_QEMU_TOOLS); do command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; done; \
	[ -e /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/librdimon.a ] || missing="$$missing newlib"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y $(ARM_QEMU_PACKAGES); \
	  else \
	    echo "missing:$$missing; install as root: apt-get install $(ARM_QEMU_PACKAGES)"; \
	  fi; \
	fi

# The docs extra: Sphinx, myst-nb, MathJax, Playwright (tests/docs/ builds the site).
$(BIN)/.docs-installed: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet -e ".[test,docs]"
	touch $@

setup-docs: $(BIN)/.docs-installed

# Debian's Chromium for the browser test of the site (tests/docs/test_site.py): installed
# with apt-get when /usr/bin/chromium is missing and we are root (as CI is).
CHROMIUM ?= /usr/bin/chromium
setup-chromium:
	@if [ ! -x $(CHROMIUM) ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium fonts-dejavu-core; \
	  else \
	    echo "make: $(CHROMIUM) is missing; install Debian's chromium (apt-get install chromium) as root" >&2; exit 1; \
	  fi; \
	fi

# Every Debian package the tests need.
setup-system: setup-arm-qemu setup-chromium

run: setup
	@for f in $(EXAMPLES); do \
	  echo "== $$f"; \
	  $(BIN)/symdesign design $$f || exit $$?; \
	  $(BIN)/symdesign check $$f || exit $$?; \
	done
	$(BIN)/symdesign regenerate
	$(BIN)/symdesign report --out report

test: setup setup-docs setup-system
	$(BIN)/python -m pytest --numprocesses=auto --maxprocesses=4 --dist loadgroup --durations=25

docs: setup-docs
	$(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html

notebooks: setup-docs
	$(BIN)/python -m pytest -q tests/test_notebooks.py

bench: setup
	$(BIN)/python benchmarks/bench_design.py
	$(BIN)/python benchmarks/bench_codegen.py
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/bench_c2d.py
	$(BIN)/python benchmarks/bench_deadbeat_program.py
	$(BIN)/python benchmarks/bench_startup.py
	$(BIN)/python benchmarks/bench_cortex_m4.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis report docs/_build docs/api docs/reference
