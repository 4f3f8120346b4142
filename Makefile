# Two entry points for a fresh machine; each creates the virtual environment it needs.
#   make demo   — set up .venv and run the main job
#   make test   — set up .venv (with dev tools) and run lint, format check, type check, tests
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cksum pyproject.toml | cut -d' ' -f1)

.PHONY: demo test browser lint typecheck pytest urdf clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	rm -f $(VENV)/.installed-* && touch $@

demo: $(STAMP)
	$(BIN)/wristdyn demo

test: $(STAMP) browser lint typecheck pytest

# Headless Chromium for the browser tests (Debian packages; needs root, as in CI).
# Without it those tests skip and say why.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	      || echo "could not install chromium: browser tests will skip"; \
	  else echo "chromium not found and not root: browser tests will skip"; fi; }

lint: $(STAMP)
	$(BIN)/ruff check wristdyn tests benchmarks
	$(BIN)/ruff format --check wristdyn tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP)
	$(BIN)/python -m pytest -q

urdf: $(STAMP)
	$(BIN)/wristdyn urdf

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
