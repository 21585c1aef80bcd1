# contactgen: what a person wants to do, each target working from a fresh clone.
PY      ?= .venv/bin/python
CC      ?= gcc
CFLAGS  ?= -std=c99 -O2 -Wall -Wextra -pedantic -Werror
SCENES  := $(sort $(wildcard scenes/*.toml))
BUILD   := build

.PHONY: all venv generate check-generated demo test test-quick bench clean

all: demo

# Python environment with the pinned versions of pyproject.toml
venv: .venv/.done
.venv/.done: pyproject.toml
	python3 -m venv .venv
	.venv/bin/pip install -q --upgrade pip
	.venv/bin/pip install -q -e '.[test]'
	touch $@

# Regenerate every scene's C under generated/ (deterministic, checked in)
generate: venv
	$(PY) -m codegen generate $(SCENES)
	$(PY) -m codegen generate --single scenes/paper_pr.toml

# Fail (with the diff) if generated/ is stale
check-generated: venv
	$(PY) -m codegen generate --check --quiet $(SCENES)
	$(PY) -m codegen generate --check --quiet --single scenes/paper_pr.toml

# The main job: generate, compile and run the paper's example
demo: venv
	$(PY) -m codegen generate scenes/paper_pr.toml
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -Igenerated/paper_pr examples/paper_demo.c generated/paper_pr/paper_pr.c -lm -o $(BUILD)/paper_demo
	./$(BUILD)/paper_demo

# Every test (CI runs this)
test: venv
	$(PY) -m pytest -q -n 2

# The quick subset
test-quick: venv
	$(PY) -m pytest -q -n 2 -m "not slow"

bench: venv
	$(PY) bench/bench.py

clean:
	rm -rf $(BUILD)
