# heteroswarm: set-up-and-go targets. Each creates .venv and installs the
# project into it when needed, so a fresh clone needs only `make demo` or
# `make test`; `make test` also apt-installs the AVR toolchain, simavr and avrdude
# when they are missing (the firmware tests build and run the firmware), and
# Chromium (the dashboard's browser tests).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

FLOORS := .venv-floors
# Seconds the minimum-versions job may take, install included (CI's clock is 90 min).
FLOORS_TIMEOUT ?= 1500

.PHONY: demo test test-floors lint bench docs firmware firmware-deps browser-deps clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,dask,docs]'
	@touch $(STAMP)

# The main job on the embedded default: the paper's experiments, quick, with
# their figures, data and report.md in demo-output/ (a rerun reuses them).
demo: $(STAMP)
	$(VENV)/bin/heteroswarm reproduce --quick --out demo-output

# Both cores (pytest-xdist; a module's tests stay on one worker, so its fixtures are
# made once); a hung test fails after pytest-timeout's limit (pyproject.toml). Bytecode
# is written even where PYTHONDONTWRITEBYTECODE is set: each of the suite's many
# command-line runs would otherwise compile the package's sources again.
test: $(STAMP) firmware-deps browser-deps
	env -u PYTHONDONTWRITEBYTECODE $(VENV)/bin/pytest -q -n auto --dist loadfile

# The lowest versions pyproject.toml allows (uv's lowest-direct resolution) in their
# own venv, and the tests marked floors (tests/conftest.py): is every floor true?
test-floors: $(STAMP)
	$(PY) -m pip install --quiet uv
	@test -x $(FLOORS)/bin/python || $(VENV)/bin/uv venv --quiet --python $(PYTHON) $(FLOORS)
	timeout $(FLOORS_TIMEOUT) $(VENV)/bin/uv pip install --quiet --python $(FLOORS)/bin/python \
		--resolution lowest-direct -e '.[test,dask]'
	NUMBA_CACHE_DIR=$(abspath $(FLOORS))/numba-cache timeout $(FLOORS_TIMEOUT) \
		$(FLOORS)/bin/python -m pytest -q -m floors -n 2 -p no:cacheprovider

# ruff's rules of pyproject.toml ([tool.ruff]) over the whole tree; not part of make test.
lint: $(STAMP)
	$(VENV)/bin/ruff check .

firmware-deps:
	$(MAKE) -C robots_firmware deps

# The dashboard's browser tests drive Debian's headless Chromium (through
# Playwright, which downloads no browser): apt-get install it when missing.
CHROMIUM := /usr/bin/chromium
browser-deps:
	@if [ -x $(CHROMIUM) ]; then echo "Chromium: installed"; exit 0; fi; \
	if ! command -v apt-get >/dev/null 2>&1; then \
	  echo "error: $(CHROMIUM) is missing and there is no apt-get here; install Chromium by hand" >&2; exit 1; fi; \
	SUDO=""; if [ "$$(id -u)" != 0 ]; then SUDO=sudo; \
	  command -v sudo >/dev/null 2>&1 || { echo "error: Chromium is missing; run as root or install sudo" >&2; exit 1; }; fi; \
	echo "installing: chromium"; \
	$$SUDO apt-get update && $$SUDO env DEBIAN_FRONTEND=noninteractive \
	  apt-get install -y --no-install-recommends chromium

# PARAMS=runs/x goes on to robots_firmware/Makefile, which looks a relative
# path up from where make was started, then from here (the repository root).
firmware: $(STAMP)
	$(MAKE) -C robots_firmware PYTHON=$(abspath $(PY))

bench: $(STAMP)
	$(PY) bench/run.py

# The documentation site in site/: strict (a broken link, a missing API object
# or an unknown table marker fails), the getting-started notebook executed.
docs: $(STAMP)
	HETEROSWARM_DOCS_EXECUTE=true NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

clean:
	rm -rf $(VENV) $(FLOORS) build *.egg-info .pytest_cache demo-output reproduction site bench/results.json
	$(MAKE) -C robots_firmware clean
