# Taskstack — `make run` serves the playground, `make test` runs every test.
# Both create .venv on a fresh machine and install the project first.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install run webui test lint bench reproduce clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

# Serves the playground: REST API + web UI on :8000, the Viser 3D scene on :8080.
run: install webui
	$(VENV)/bin/taskstack serve

webui:
	@if [ -f webui/package.json ]; then cd webui && npm ci --no-audit --no-fund && npm run build; fi

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check tasks server benchmarks tests

test: lint
	$(PY) -m pytest -q

bench: install
	$(VENV)/bin/taskstack bench accuracy
	$(VENV)/bin/taskstack bench dt
	$(VENV)/bin/taskstack bench hotstart

# The letter's robot experiments (dual-arm, didactical): markdown report + plots.
reproduce: install
	$(PY) -m benchmarks.reproduce

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis benchmarks/out
