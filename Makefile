# contactgen: what a person wants to do, each target working from a fresh clone.
PY      ?= .venv/bin/python
CC      ?= gcc
CFLAGS  ?= -std=c99 -O2 -Wall -Wextra -pedantic -Werror
SCENES  := $(sort $(wildcard scenes/*.toml))
BUILD   := build
# the scene-independent C every generated scene links (cone library, integrator)
RUNTIME_SRC := $(sort $(wildcard runtime/cc_*.c))
RUNTIME_H   := $(sort $(wildcard runtime/cc_*.h))

.PHONY: all venv generate check-generated demo figures test test-quick bench fuzz fuzz-long cross qemu-test size clean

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
	$(PY) -m codegen generate $(filter-out scenes/paper_pr.toml,$(SCENES))
	$(PY) -m codegen generate --both scenes/paper_pr.toml

# Fail (with the diff) if generated/ is stale
check-generated: venv
	$(PY) -m codegen generate --check --quiet $(filter-out scenes/paper_pr.toml,$(SCENES))
	$(PY) -m codegen generate --check --quiet --both scenes/paper_pr.toml

# The main job: generate, compile and run the paper's example: start intervals,
# theta_crit, and both cases time-scaled by the phase-plane integrator
demo: venv
	$(PY) -m codegen generate scenes/paper_pr.toml
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -Iruntime -Igenerated/paper_pr examples/paper_demo.c generated/paper_pr/paper_pr.c \
	  $(RUNTIME_SRC) -lm -o $(BUILD)/paper_demo
	$(CC) $(CFLAGS) -Iruntime -Igenerated/paper_pr examples/paper_plan.c $(RUNTIME_SRC) \
	  generated/paper_pr/paper_pr.c -lm -o $(BUILD)/paper_plan
	./$(BUILD)/paper_demo
	@echo
	./$(BUILD)/paper_plan

# Every test (CI runs this)
test: venv
	$(PY) -m pytest -q -n 2

# The quick subset
test-quick: venv
	$(PY) -m pytest -q -n 2 -m "not slow"

# Phase portraits like the paper's Fig 3 and 4 and a strip of snapshots (docs/figures/*.png)
figures: venv
	MPLBACKEND=Agg $(PY) examples/figures.py

bench: venv
	$(PY) bench/bench.py
	$(PY) bench/bench_integrator.py

# Cortex-M4F (and M33) builds under QEMU: docs/embedded.md
cross:
	$(MAKE) -f embedded/embedded.mk cross
qemu-test: venv
	$(MAKE) -f embedded/embedded.mk qemu-test PY=$(PY)
size: venv
	$(MAKE) -f embedded/embedded.mk size PY=$(PY)

# libFuzzer + ASan + UBSan on every public function of every generated scene
FUZZ_SECONDS ?= 600
FUZZ_SCENES  := $(filter-out runtime,$(notdir $(wildcard generated/*)))
build/fuzz/fuzz_%: fuzz/fuzz_scene.c generated/%/%.c generated/%/%.h $(RUNTIME_SRC) $(RUNTIME_H)
	@mkdir -p build/fuzz
	clang -g -O1 -Wall -Wextra -Werror -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  -DSCENE=$* -DSCENE_UPPER=$$(echo $* | tr a-z A-Z) -DSCENE_REAL=$(if $(findstring _f32,$*),float,double) \
	  -include generated/$*/$*.h -Iruntime \
	  fuzz/fuzz_scene.c generated/$*/$*.c $(RUNTIME_SRC) -lm -o $@

build/fuzz/fuzz_runtime: fuzz/fuzz_runtime.c $(RUNTIME_SRC) $(RUNTIME_H) generated/paper_pr/paper_pr.c
	@mkdir -p build/fuzz
	clang -g -O1 -Wall -Wextra -Werror -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  -Iruntime -Igenerated/paper_pr fuzz/fuzz_runtime.c $(RUNTIME_SRC) generated/paper_pr/paper_pr.c -lm -o $@

build/fuzz/fuzz_runtime_f32: fuzz/fuzz_runtime.c $(RUNTIME_SRC) $(RUNTIME_H) generated/paper_pr_f32/paper_pr_f32.c
	@mkdir -p build/fuzz
	clang -g -O1 -Wall -Wextra -Werror -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  -DFUZZ_F32 -DCC_SINGLE -Iruntime -Igenerated/paper_pr_f32 fuzz/fuzz_runtime.c $(RUNTIME_SRC) generated/paper_pr_f32/paper_pr_f32.c -lm -o $@

fuzz: $(addprefix build/fuzz/fuzz_,$(FUZZ_SCENES)) build/fuzz/fuzz_runtime build/fuzz/fuzz_runtime_f32
	for s in $(FUZZ_SCENES); do ./build/fuzz/fuzz_$$s -runs=40000 -seed=1 -artifact_prefix=build/fuzz/ || exit 1; done
	./build/fuzz/fuzz_runtime -runs=600 -seed=1 -artifact_prefix=build/fuzz/
	./build/fuzz/fuzz_runtime_f32 -runs=600 -seed=1 -artifact_prefix=build/fuzz/

# the long run: FUZZ_SECONDS per scene; prints how many inputs each tried
fuzz-long: $(addprefix build/fuzz/fuzz_,$(FUZZ_SCENES)) build/fuzz/fuzz_runtime build/fuzz/fuzz_runtime_f32
	for s in $(FUZZ_SCENES) runtime runtime_f32; do mkdir -p build/fuzz/corpus_$$s; echo "fuzz_$$s:"; \
	  ./build/fuzz/fuzz_$$s build/fuzz/corpus_$$s -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    -artifact_prefix=build/fuzz/ 2>&1 | grep -E "number_of_executed_units|ERROR|property" ; done

clean:
	rm -rf $(BUILD)
