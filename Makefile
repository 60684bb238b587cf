# mmsgen: all set-up goes through this file. `make demo` and `make test` work on a fresh clone.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
MODELS := $(wildcard models/*.yaml)

.PHONY: all venv view browser demo check test docs reference bench generated check-generated toolchain cross firmware misra clean

all: test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	@# setuptools boxes an "InformationOnly" note on every editable install (the package maps the top-level
	@# templates/, so it installs through a path finder); pip 25+ shows it even with -q: silenced by its text
	PYTHONWARNINGS="ignore:Editable installation" $(BIN)/python -m pip install -q -e '.[test,sweep,docs,urdf,dev,control]'
	touch $(STAMP)

venv: $(STAMP)

## view: bundle the 3D viewer (web/view.js) with three.js from its npm package (versions pinned in
## web/package-lock.json, checked by npm) into mmsgen/viewer.js, three.js's licence beside it (files of the
## package itself: a directory under mmsgen/ would be a package setuptools warns of at every install)
VIEW := mmsgen/viewer.js
view: $(VIEW)
$(VIEW): web/view.js web/package.json web/package-lock.json
	@command -v npm >/dev/null 2>&1 || { \
	  echo "installing nodejs and npm (Debian) to bundle the 3D viewer"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq nodejs npm >/dev/null; }
	@command -v npm >/dev/null 2>&1 || { echo "make view: needs Node.js and npm (Debian: apt-get install npm)"; exit 1; }
	cd web && npm ci --no-audit --no-fund --loglevel=error
	rm -rf mmsgen/web
	web/node_modules/.bin/esbuild web/view.js --bundle --minify --format=iife --target=es2020 \
	  --legal-comments=eof --log-level=warning --outfile=$(VIEW).tmp
	cp web/node_modules/three/LICENSE mmsgen/three.LICENSE.txt
	mv $(VIEW).tmp $(VIEW)

## demo: generate, compile and simulate the benchmark bicycle, run the paper's two experiments
## (scenarios/), print a summary beside the paper's numbers and write plots to out/demo
demo: $(STAMP) $(VIEW)
	$(BIN)/python -m mmsgen.demo out/demo

## check: the fast tier, well under two minutes: the linter (ruff) and the type checker (mypy) on
## the package, then the unit tests of each stage on hand-worked cases and the layer rules (tests/unit)
check: $(STAMP)
	$(BIN)/ruff check mmsgen tools tests bench
	$(BIN)/mypy mmsgen
	$(BIN)/python -m pytest -q -p no:cacheprovider tests/unit

## test: the whole suite on two pytest workers (installs the Cortex-M cross toolchain and cppcheck first when missing);
## a module whose fixtures derive a peer or import a robot runs on one worker (xdist_group), so they are made once
test: $(STAMP) $(VIEW) toolchain browser check-generated
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

## reference: rewrite the committed reference pages (docs/cli.md, docs/python-api.md) from the code
reference: $(STAMP)
	$(BIN)/python -m tools.manual write

## docs: the manual (MkDocs, strict: no broken link, no page outside the navigation) into out/site
docs: $(STAMP) reference
	$(BIN)/mkdocs build --strict -q -d out/site
	@echo "the manual is in out/site/index.html"

## toolchain: arm-none-eabi-gcc and newlib, and cppcheck (MISRA C:2012 addon), from Debian's packages,
## when missing (needs root, as in CI)
toolchain:
	@command -v cppcheck >/dev/null 2>&1 || { \
	  echo "installing cppcheck (Debian) for the MISRA C:2012 check"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq cppcheck >/dev/null \
	  || echo "warning: could not install cppcheck; the MISRA tests will be skipped"; }
	@command -v arm-none-eabi-gcc >/dev/null 2>&1 || { \
	  echo "installing gcc-arm-none-eabi (Debian) for the Cortex-M builds"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq gcc-arm-none-eabi libnewlib-arm-none-eabi binutils-arm-none-eabi >/dev/null \
	  || echo "warning: could not install the cross toolchain; the Cortex-M tests will fail"; }

## browser: Debian's Chromium, for the viewer's tests in a real browser (headless), when missing
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium (Debian) for the 3D viewer's browser tests"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium >/dev/null \
	  || echo "warning: could not install chromium; the viewer's browser tests will fail"; }

## check-generated: generated/ is what `mmsgen generate` emits now (a diff and exit 1 otherwise)
check-generated: $(STAMP)
	@for m in $(MODELS); do \
	  stem=$$(basename $$m .yaml); \
	  $(BIN)/mmsgen check $$m generated/$$stem || exit 1; \
	done

## misra: every shipped model in both real types against MISRA C:2012 (cppcheck's addon; about 2 min)
misra: $(STAMP) toolchain
	$(BIN)/python -m tools.misra

## cross: build every shipped model for a Cortex-M4F (float and double); code size and stack use
cross: $(STAMP) toolchain
	$(BIN)/python -m tools.firmware

## firmware: build and run the example firmware loop on the host, and build it for Cortex-M
firmware: $(STAMP) toolchain
	$(MAKE) -C examples/firmware MMSGEN=$(CURDIR)/$(BIN)/mmsgen run arm

## bench: generation time, operation counts and C timings against the Kane's-method peer, then the
## scaling benchmark, the sweep throughput and the bicycle-rider models against SymBRiM; writes
## bench/{results,scaling,sweep,riders}.json
bench: $(STAMP)
	$(BIN)/python bench/run.py
	$(BIN)/python bench/scaling.py
	$(BIN)/python bench/sweep.py
	$(BIN)/python bench/riders.py

## generated: rewrite the committed C of every shipped model (generated/<model>/)
generated: $(STAMP)
	@for m in $(MODELS); do \
	  stem=$$(basename $$m .yaml); \
	  $(BIN)/mmsgen generate $$m -o generated/$$stem -q || exit 1; \
	  echo "generated/$$stem"; \
	done

clean:
	rm -rf out build .pytest_cache mmsgen/web mmsgen/viewer.js mmsgen/three.LICENSE.txt web/node_modules
