# Set-up and entry points. `make install` is idempotent: it installs SWI-Prolog from Debian when
# `swipl` is missing, creates .venv in the repo root and installs the package (editable) into it.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out/scenario-a

.PHONY: install demo test test-slow test-prolog bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@command -v swipl >/dev/null 2>&1 || { \
	  echo "installing SWI-Prolog (swi-prolog-nox) from Debian"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq swi-prolog-nox; }
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "$(PYTHON) is required"; exit 1; }
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@touch $(STAMP)

demo: install
	$(VENV)/bin/ontoplan evaluate scenes/scenario-a.yaml
	$(VENV)/bin/ontoplan plan scenes/scenario-a.yaml --seed 1 --time-limit 120 --out $(OUT)

test: install
	$(PY) -m pytest

test-slow: install
	$(PY) -m pytest -m slow

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
