# Two entry points for a fresh machine; each creates the virtual environment it needs.
#   make demo   — set up .venv from the lock and run the main job
#   make test   — set up .venv (with dev tools) from the lock and run lint, format check, type check, tests
# The environment is installed from requirements.lock (every package pinned, the versions that
# passed CI); pyproject.toml keeps the ranges that people who depend on wristdyn need.
#   make lock         — re-resolve the newest versions within pyproject's ranges and rewrite the lock
#   make test-latest  — run the tests on the newest versions, unlocked (.venv-latest; not in CI)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
LOCK   := requirements.lock
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml $(LOCK) | cksum | cut -d' ' -f1)
PIP    := python -m pip install --quiet --disable-pip-version-check

.PHONY: demo test browser lint typecheck nojit pytest urdf lock test-latest clean

$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/$(PIP) -c $(LOCK) pip setuptools wheel
	$(BIN)/$(PIP) -c $(LOCK) -e '.[dev]'
	rm -f $(VENV)/.installed-* && touch $@

demo: $(STAMP)
	$(BIN)/wristdyn demo

test: $(STAMP) browser lint typecheck nojit pytest

# Headless Chromium for the browser tests (Debian packages; needs root, as in CI).
# Without it those tests skip and say why.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	      || echo "could not install chromium: browser tests will skip"; \
	  else echo "chromium not found and not root: browser tests will skip"; fi; }

lint: $(STAMP)
	$(BIN)/ruff check wristdyn tests benchmarks examples
	$(BIN)/ruff format --check wristdyn tests benchmarks examples

typecheck: $(STAMP)
	$(BIN)/mypy

# The element laws as plain Python (numba's JIT off): the same code is its own pure-Python reference.
nojit: $(STAMP)
	NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -q -p no:cacheprovider tests/test_laws.py tests/test_hydraulics.py tests/test_circuit.py

pytest: $(STAMP)
	$(BIN)/python -m pytest -q

urdf: $(STAMP)
	$(BIN)/wristdyn urdf

# Refresh the lock: resolve the newest versions in a scratch environment, then pin them all.
# Run `make test` afterwards and commit requirements.lock only if it passes.
lock:
	rm -rf .venv-lock && $(PYTHON) -m venv .venv-lock
	.venv-lock/bin/$(PIP) --upgrade pip setuptools wheel
	.venv-lock/bin/$(PIP) -e '.[dev]'
	{ echo "# The whole environment of 'make demo' / 'make test', pinned: written by 'make lock' on"; \
	  echo "# $$(.venv-lock/bin/python -c 'import platform; print(platform.python_implementation(), platform.python_version(), platform.machine())')."; \
	  echo "# Used as pip constraints (-c), so a package another Python or platform does not need is ignored."; \
	  .venv-lock/bin/python -m pip freeze --all --exclude-editable | grep -v '^wristdyn'; } > $(LOCK)
	rm -rf .venv-lock

# The newest versions within pyproject's ranges, not the lock: what a user who pip-installs today gets.
test-latest:
	rm -rf .venv-latest && $(PYTHON) -m venv .venv-latest
	.venv-latest/bin/$(PIP) --upgrade pip setuptools wheel
	.venv-latest/bin/$(PIP) --upgrade -e '.[dev]'
	.venv-latest/bin/python -m pip freeze --exclude-editable | tr '\n' ' '; echo
	NUMBA_CACHE_DIR=$$(mktemp -d) .venv-latest/bin/python -m pytest -q

clean:
	rm -rf $(VENV) .venv-lock .venv-latest .pytest_cache .mypy_cache .ruff_cache
