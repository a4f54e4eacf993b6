# imageform: two commands do all set-up on a fresh machine:
#   make demo   create .venv, install everything (libllvm19 and chromium too, as root), run the demo
#   make test   ruff, then the fast test tier (what CI runs); prints the 15 slowest tests
#   make lint   ruff, and the layer order (lint-imports: docs/architecture.md)
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.imageform-installed

.PHONY: all env llvm chromium demo lint test validate readme bench figures clean

all: test

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

llvm:
	@bash tools/ensure-llvm.sh

# the HTML reports' browser tests drive Debian's chromium (tests/browser.py)
chromium:
	@bash tools/ensure-chromium.sh

env: $(STAMP) llvm chromium

demo: env
	$(PY) -m imageform demo

lint: env
	$(VENV)/bin/ruff check src tests tools benchmarks
	$(VENV)/bin/lint-imports

# pytest exits 5 when it collected no test: that is a failure here, never a silent pass.
test: lint
	$(PY) -m pytest -q -m "not slow" --durations=15

validate: env
	$(PY) -m pytest -q -m slow
	$(PY) -m imageform validate
	$(PY) tools/readme_table.py

readme: env
	$(PY) -m imageform validate --quick
	$(PY) tools/readme_table.py

bench: env
	$(PY) benchmarks/run.py

figures: env
	$(PY) -m imageform figures

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis src/*.egg-info
