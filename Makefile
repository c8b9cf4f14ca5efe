# Taskstack — `make run` serves the playground, `make test` runs every test.
# Both create .venv on a fresh machine and install the project first.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install run webui chromium test lint docs bench soak reproduce clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,docs]'
	touch $(STAMP)

install: $(STAMP)

# Serves the playground: REST API + web UI on :8000, the Viser 3D scene on :8080.
run: install webui
	$(VENV)/bin/taskstack serve

# The web UI: npm packages from the registry (package-lock.json), built into server/web/ (the
# package's data: `taskstack serve` and the wheel find it there; `pip wheel .` builds it too).
webui: webui/node_modules/.installed
	cd webui && npm run build

webui/node_modules/.installed: webui/package.json webui/package-lock.json
	cd webui && npm ci --no-audit --no-fund
	touch $@

# Browser tests drive Debian's Chromium (no browser download); installed here when missing.
chromium:
	@command -v chromium >/dev/null || { [ "$$(id -u)" = 0 ] && apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; } || \
	  { echo "install Debian's chromium (apt-get install chromium) for the browser tests" >&2; exit 1; }

# The API reference from the docstrings into site/ (mkdocs.yml; a warning fails the build).
docs: install
	$(PY) -m mkdocs build --strict --quiet

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check tasks server benchmarks tests examples docs/hooks setup.py

test: lint docs webui chromium
	$(PY) -m pytest -q
	cd webui && npm test
	cd webui && node --test --test-reporter=spec e2e/

bench: install
	$(VENV)/bin/taskstack bench accuracy
	$(VENV)/bin/taskstack bench dt
	$(VENV)/bin/taskstack bench hotstart

# A 10-minute soak of `taskstack serve` (not part of `make test`): prints its table, exit 1 on a miss.
soak: install
	$(VENV)/bin/taskstack bench soak --minutes 10

# The letter's robot experiments (dual-arm, didactical): markdown report + plots.
reproduce: install
	$(PY) -m taskstack.benchmarks.reproduce

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis site benchmarks/out webui/node_modules \
	  server/web build dist *.egg-info
