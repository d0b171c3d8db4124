# Two commands do everything on a fresh machine:
#   make demo   the paper's simulation (Fig. 3) -> results/paper/
#   make test   the test suite
# Both create .venv and install the pinned dependencies the first time.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed-stamp

.PHONY: setup demo test test-all browser derive bench clean example-c example-controller study mutation docs seeds

setup: $(STAMP)

$(STAMP): pyproject.toml requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/slungload simulate --scenario paper --method rk4 --dt 0.01 --t-final 10 --out results/paper --force --animate

test: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

test-all: $(STAMP) browser docs
	$(PY) -m pytest -q

# The documentation site: docs/*.md and the API reference from the docstrings -> site/ (warnings are errors)
DOCS_STAMP = $(VENV)/.docs-stamp
$(DOCS_STAMP): $(STAMP) requirements-docs.txt
	$(PY) -m pip install --quiet -r requirements-docs.txt
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet

# Debian's Chromium for the viewer's browser test (a slow test: make test-all runs it)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  { echo "installing Debian's chromium for the browser test"; \
	    ($(SUDO) apt-get install -y -q chromium >/dev/null 2>&1 || ($(SUDO) apt-get update -q >/dev/null && $(SUDO) apt-get install -y -q chromium >/dev/null)) \
	    || { echo "could not install chromium (apt-get): the viewer's browser test will fail"; exit 1; }; }

derive: $(STAMP)
	$(PY) -m derive

# Mutation testing of derive/, runtime/ and the package (not part of `make test`: a suite run per mutant)
mutation: $(STAMP)
	mkdir -p results && $(PY) tools/mutation.py --json results/mutation.json

# The default suite's property tests under 20 random seeds (does it flake?): tools/seeds.py
seeds: $(STAMP)
	$(PY) tools/seeds.py --seeds 1-20

# the peers of make bench beyond the test pins (SymForce; CasADi is pinned for the tests already)
BENCH_STAMP = $(VENV)/.bench-stamp
$(BENCH_STAMP): $(STAMP) requirements-bench.txt
	$(PY) -m pip install --quiet -r requirements-bench.txt
	touch $(BENCH_STAMP)

bench: $(BENCH_STAMP)
	$(PY) benchmarks/bench.py

clean:
	rm -rf $(VENV) results site .pytest_cache .hypothesis

# The generated C on its own: a C99 program that runs the paper's scenario (no Python)
CSTRICT = -std=c99 -Wall -Wextra -Werror -pedantic -O2
example-c:
	mkdir -p build
	$(CC) $(CSTRICT) -Igenerated -o build/paper_scenario examples/c/paper_scenario.c generated/slungload_*.c -lm
	./build/paper_scenario

# The controller alone, as embedded: u_cl at the header's default parameters and gains; the linker
# keeps only what slungload_closed_loop_input reaches (--gc-sections). Reads z and jets on stdin.
example-controller:
	mkdir -p build
	$(CC) $(CSTRICT) -ffunction-sections -fdata-sections -Igenerated -o build/controller examples/c/controller.c \
		generated/slungload_*.c -Wl,--gc-sections -lm
	@echo "build/controller: $$(wc -c < build/controller) bytes; its slungload functions:"; nm build/controller | grep ' T slungload' | cut -c20-

# The README's study: sweeps of studies/*.toml -> docs/study/ (figures, tables)
study: $(STAMP)
	rm -rf results/study  # every run computed by these kernels (a sweep refuses to resume other kernels' runs)
	for s in taut_region yaw_offset mismatch_wind; do \
	  $(VENV)/bin/slungload sweep --spec studies/$$s.toml --out results/study/$$s --no-progress || exit 1; \
	done
	$(PY) studies/report.py results/study docs/study
	$(PY) studies/control_rate.py docs/study
	$(PY) studies/floquet.py docs/study
	$(PY) studies/realistic_loop.py docs/study
	$(PY) studies/hybrid_gusts.py docs/study
	$(PY) studies/monte_carlo.py docs/study
