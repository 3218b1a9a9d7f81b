# Set-up and entry points. `make install` is idempotent: it installs SWI-Prolog from Debian when
# `swipl` is missing, creates .venv in the repo root and installs the package (editable) into it.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out/scenario-a

.PHONY: install system-deps demo test test-slow clean

install: $(STAMP)

# Debian packages, each installed only when its command is missing: SWI-Prolog (the rule base),
# a Java runtime (HermiT, the OWL reasoner owlready2 ships, runs on it), venv support for Python,
# Chromium and its WebDriver (tests/test_page.py drives the web page in them, at these paths).
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
APT := DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends

system-deps:
	@need=""; \
	command -v swipl >/dev/null 2>&1 || need="$$need swi-prolog-nox"; \
	command -v java >/dev/null 2>&1 || need="$$need default-jre-headless"; \
	[ -x /usr/bin/chromium ] || need="$$need chromium"; \
	[ -x /usr/bin/chromedriver ] || need="$$need chromium-driver"; \
	command -v $(PYTHON) >/dev/null 2>&1 || need="$$need python3 python3-venv"; \
	$(PYTHON) -c 'import ensurepip, venv' >/dev/null 2>&1 || need="$$need python3-venv"; \
	if [ -n "$$need" ]; then echo "installing from Debian:$$need"; \
	  $(SUDO) apt-get update -qq && $(APT) $$need; fi

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system-deps
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[all,test]'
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
