# Two entry points on a fresh machine: `make demo` and `make test`.
# Each creates .venv and installs what it needs (runtime only for the demo, dev extras for tests).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
RUNTIME_STAMP := $(VENV)/.runtime-installed
DEV_STAMP := $(VENV)/.dev-installed
OUT ?= out/demo
CHROMIUM := /usr/bin/chromium
CHROMIUM_LOG := out/chromium-install.log

.PHONY: demo test lint format bench docs-images clean clean-numba chromium

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(RUNTIME_STAMP): pyproject.toml | $(VENV)/bin/python
	$(PY) -m pip install -q -e .
	touch $@

$(DEV_STAMP): pyproject.toml | $(VENV)/bin/python
	$(PY) -m pip install -q -e '.[dev]'
	touch $@ $(RUNTIME_STAMP)

demo: $(RUNTIME_STAMP)
	$(VENV)/bin/safecobot demo --out $(OUT)
	$(VENV)/bin/safecobot run assembly --out out/assembly

# ruff (lint and format) and mypy, configured in pyproject.toml; `make test` runs this first.
lint: $(DEV_STAMP)
	$(VENV)/bin/ruff check src tests examples
	$(VENV)/bin/ruff format --check src tests examples
	$(VENV)/bin/mypy

format: $(DEV_STAMP)  # rewrites files: ruff's safe fixes and the formatter
	$(VENV)/bin/ruff check --fix src tests examples
	$(VENV)/bin/ruff format src tests examples

# The web HMI's browser test drives the system Chromium (Debian chromium) with Playwright. When it
# is missing it is installed here, with a one-line notice (apt-get's output goes to a log). Where
# it cannot be installed (no root, no sudo, no network) the browser test is skipped with its
# reason, except where SAFECOBOT_REQUIRE_BROWSER=1 (CI sets it: there it must run).
chromium:
	@if [ ! -x $(CHROMIUM) ]; then \
		mkdir -p $(dir $(CHROMIUM_LOG)); \
		echo "make: Chromium is missing; installing Debian's chromium with apt-get for the browser test (log: $(CHROMIUM_LOG))"; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo "sudo -n" ); \
		if ! { $$SUDO apt-get update -q && $$SUDO apt-get install -y -q chromium; } > $(CHROMIUM_LOG) 2>&1; then \
			echo "make: could not install Chromium (see $(CHROMIUM_LOG)); the browser test will be skipped"; \
		fi; \
	fi

test: lint chromium
	$(PY) -m pytest -n 2 -q

bench: $(DEV_STAMP)
	$(VENV)/bin/safecobot bench dynamics

# The pictures of docs/hmi.md, taken by the browser test on the twin (a deliberate step: `make test`
# writes its screenshots to a temporary folder and never touches docs/).
docs-images: $(DEV_STAMP) chromium
	SAFECOBOT_UPDATE_SCREENSHOTS=1 $(PY) -m pytest -q tests/apps/test_viewer_browser.py

clean: clean-numba
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache

clean-numba:  # Numba's caches only (needed after editing robots/_layout.py or _kernel_call.py); keeps .venv
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
