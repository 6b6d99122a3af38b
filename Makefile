# cbfdocs: every target sets up what it needs (virtual environment in .venv).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMP := $(VENV)/.installed
# The CPU build of torch. On this project's machines the wheel lies on disk;
# elsewhere, see README ("CPU-only torch") for the extra pip arguments.
TORCH_PIP_ARGS ?= torch==2.13.0
SPHINXOPTS ?=
SPHINX := $(VENV)/bin/sphinx-build -W -n --keep-going
BUILD := docs/_build
CHROMIUM ?= /usr/bin/chromium

.PHONY: help venv html html-noplot serve test test-full lint check-config pytest chromium bench clean

help:
	@echo "make html         build the course site into $(BUILD)/html (runs every demo)"
	@echo "make html-noplot  build the site without running the gallery (fast prose edits)"
	@echo "make serve        serve the built site on http://127.0.0.1:8000"
	@echo "make test         lint, unit/property/gallery tests, strict site build, browser checks"
	@echo "make test-full    make test plus the long sweeps (full-length slider runs, gallery reruns)"
	@echo "make check-config the publishing workflow, .readthedocs.yaml and CITATION.cff"
	@echo "make bench        speed and size figures, printed as a table"
	@echo "make clean        remove build outputs (keeps .venv)"

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q $(TORCH_PIP_ARGS)
	$(PIP) install -q -e '.[docs,dev,learning]'
	touch $(STAMP)

html: $(STAMP)
	$(SPHINX) -b html $(SPHINXOPTS) docs $(BUILD)/html

html-noplot: $(STAMP)
	$(SPHINX) -b html -D plot_gallery=0 $(SPHINXOPTS) docs $(BUILD)/html

# A static server that answers byte ranges (videos can be scrubbed), unlike `-m http.server`.
serve: $(STAMP)
	$(PY) docs/_ext/serve_site.py --bind 127.0.0.1 --port 8000 $(BUILD)/html

lint: $(STAMP)
	$(VENV)/bin/ruff check cbfdocs tests gallery benchmarks docs/conf.py docs/_ext
	$(VENV)/bin/ruff format --check cbfdocs tests gallery benchmarks docs/conf.py docs/_ext
	$(VENV)/bin/mypy

# The hosting files against their published schemas, offline: check-jsonschema's vendored
# copies (--builtin-schema, never a download) and actionlint's own knowledge of the actions.
WORKFLOWS := $(wildcard .github/workflows/*.yml)
CHECK_JSONSCHEMA := $(VENV)/bin/check-jsonschema --builtin-schema
check-config: $(STAMP)
	$(CHECK_JSONSCHEMA) vendor.github-workflows $(WORKFLOWS)
	$(CHECK_JSONSCHEMA) custom.github-workflows-require-timeout $(WORKFLOWS)
	$(VENV)/bin/actionlint $(WORKFLOWS)
	$(CHECK_JSONSCHEMA) vendor.readthedocs .readthedocs.yaml
	$(CHECK_JSONSCHEMA) vendor.citation-file-format CITATION.cff

# Chromium for the browser checks: installed from Debian when we may (root + apt),
# otherwise the browser tests skip with a reason.
chromium:
	@if [ -x $(CHROMIUM) ]; then echo "chromium: $(CHROMIUM)"; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	  || echo "chromium: install failed; browser tests will skip"; \
	else echo "chromium: not found at $(CHROMIUM); browser tests will skip"; fi

pytest: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -q

test: $(STAMP) lint check-config chromium html
	MPLBACKEND=Agg CBFDOCS_REQUIRE_SITE=1 $(PY) -m pytest -q

# The long statistical sweeps too: every slider setting at full length, every gallery
# script run again as a reader would run it. Run it before a release or after changing
# a demo's dynamics or filter (about twice as long as make test).
test-full: $(STAMP) lint check-config chromium html
	MPLBACKEND=Agg CBFDOCS_REQUIRE_SITE=1 CBFDOCS_FULL_TESTS=1 $(PY) -m pytest -q

bench: $(STAMP)
	MPLBACKEND=Agg $(PY) -m benchmarks

clean:
	rm -rf $(BUILD) docs/auto_examples docs/api/generated
