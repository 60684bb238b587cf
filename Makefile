# mmsgen: all set-up goes through this file. `make demo` and `make test` work on a fresh clone.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
MODELS := $(wildcard models/*.yaml)

.PHONY: all venv demo test bench generated clean

all: test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

## demo: generate, compile and simulate the benchmark bicycle; print a summary and write plots to out/demo
demo: $(STAMP)
	$(BIN)/python -m mmsgen.demo out/demo

## test: the whole suite
test: $(STAMP)
	$(BIN)/python -m pytest -q

## bench: generation time, operation counts and C timings; writes bench/results.json
bench: $(STAMP)
	$(BIN)/python bench/run.py

## generated: rewrite the committed C of every shipped model (generated/<model>/)
generated: $(STAMP)
	@for m in $(MODELS); do \
	  stem=$$(basename $$m .yaml); \
	  $(BIN)/mmsgen generate $$m -o generated/$$stem -q || exit 1; \
	  echo "generated/$$stem"; \
	done

clean:
	rm -rf out build .pytest_cache
