# Two entry points on a fresh machine: `make demo` and `make test`.
# Each creates .venv and installs what it needs (runtime only for the demo, dev extras for tests).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
RUNTIME_STAMP := $(VENV)/.runtime-installed
DEV_STAMP := $(VENV)/.dev-installed
OUT ?= out/demo

.PHONY: demo test bench clean clean-numba chromium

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
	@echo "report of the door-card assembly cell (thesis test 3): $(CURDIR)/out/assembly/report.html"

# The web HMI's browser test drives the system Chromium (Debian chromium + chromium-driver) with
# Playwright; installed here when missing (CI runs `make test` as root on a fresh Debian machine).
chromium:
	@if [ ! -x /usr/bin/chromium ]; then \
		echo "installing chromium and chromium-driver (apt-get)"; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
		$$SUDO apt-get update -q && $$SUDO apt-get install -y -q chromium chromium-driver; \
	fi

test: $(DEV_STAMP) chromium
	$(PY) -m pytest -n 2 -q

bench: $(DEV_STAMP)
	$(VENV)/bin/safecobot bench dynamics

clean: clean-numba
	rm -rf $(VENV) out .pytest_cache

clean-numba:  # Numba's caches only (needed after editing robots/_layout.py); keeps .venv
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
