# Two commands for a newcomer: `make run` (the simulator) and `make test` (the test suite).
# Both set everything up on a fresh machine: Debian packages, a virtualenv in .venv, the package.
VENV ?= .venv
BIN := $(VENV)/bin
PYTHON ?= python3
STAMP := $(VENV)/.installed

.PHONY: setup run test test-fast fmus check-fmus validate clean

setup: $(STAMP)

# PYTHONWARNINGS: setuptools' note on every editable install ("Editable installation. Please be
# careful with folders ... with the same name as your package"); ours are runner/ and viewer/.
$(STAMP): pyproject.toml tools/system-packages.txt
	tools/install-system-deps
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(BIN)/pip install --quiet -e '.[test,bench,crosscheck]'
	touch $(STAMP)

# With a display: the interactive simulator (normal mode, gamepad or keyboard, 3D viewer).
# Headless: the thesis' test mode for 25 s as fast as possible -> telemetry CSV, plots, summary.
run: setup
	@if [ -n "$$DISPLAY$$WAYLAND_DISPLAY" ]; then \
		$(BIN)/kaxan run; \
	else \
		$(BIN)/kaxan run --test --duration 25 --headless --speed 0 --telemetry out/test-mode.csv; \
	fi

TEST_ENV := SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy MPLBACKEND=Agg

# The whole suite (CI: .ci/run). A skip prints its reason (-rs); with KAXAN_STRICT_SKIPS=1 (CI)
# any skip not in tests/skips-allowed.txt fails the run.
test: setup
	$(TEST_ENV) $(BIN)/pytest -q -rs

# What a developer runs on every change: everything but the tests marked slow (and window), one
# pytest-xdist worker per core (under 2 min on 2 cores). The whole suite stays in one process:
# its window and timing tests measure this machine, not a neighbour's test.
test-fast: setup
	$(TEST_ENV) $(BIN)/pytest -q -rs -n auto -m "not slow and not window"

fmus: setup
	$(BIN)/kaxan build

check-fmus: setup
	$(BIN)/kaxan build --check

validate: setup
	$(BIN)/kaxan validate fmus/*.fmu

clean:
	rm -rf $(VENV) out build .pytest_cache
