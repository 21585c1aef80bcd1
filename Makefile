# contactgen: what a person wants to do, each target working from a fresh clone.
PY      ?= .venv/bin/python
CC      ?= gcc
CFLAGS  ?= -std=c99 -O2 -Wall -Wextra -pedantic -Werror
SCENES  := $(sort $(wildcard scenes/*.toml))
BUILD   := build
# the runtime: every runtime/cc_*.c is linked (a new file needs no rule)
RUNTIME_SRC := $(sort $(wildcard runtime/cc_*.c))
RUNTIME_HDR := $(sort $(wildcard runtime/cc_*.h))

.PHONY: all venv generate check-generated demo figures test test-quick bench fuzz fuzz-long cross qemu-test size dist clean

all: demo

# Python environment with the pinned versions of pyproject.toml: .venv/.base has
# what the generator and the demo need, .venv/.done adds the test extras
venv: .venv/.done
.venv/.base: pyproject.toml
	test -x .venv/bin/python || python3 -m venv .venv
	.venv/bin/pip install -q --upgrade pip
	.venv/bin/pip install -q -e .
	touch $@
.venv/.done: .venv/.base
	.venv/bin/pip install -q -e '.[test]'
	touch $@

# Regenerate every scene's C under generated/ (deterministic, checked in, with each
# directory's .contactgen-manifest). --force: generated/ is the generator's own and under
# version control, so a merge that changed its C without its manifest is regenerated, not refused
generate: venv
	$(PY) -m contactgen generate --force $(filter-out scenes/paper_pr.toml,$(SCENES))
	$(PY) -m contactgen generate --force --both scenes/paper_pr.toml

# Fail (with the diff) if generated/ is stale
check-generated: venv
	$(PY) -m contactgen generate --check --quiet $(filter-out scenes/paper_pr.toml,$(SCENES))
	$(PY) -m contactgen generate --check --quiet --both scenes/paper_pr.toml

# The main job: generate, compile and run the paper's example: start intervals,
# theta_crit, and both cases time-scaled by the phase-plane integrator
demo: .venv/.base generated/paper_pr/paper_pr.c
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -Iruntime -Igenerated/paper_pr examples/paper_demo.c generated/paper_pr/paper_pr.c \
	  $(RUNTIME_SRC) -lm -o $(BUILD)/paper_demo
	$(CC) $(CFLAGS) -Iruntime -Igenerated/paper_pr examples/paper_plan.c $(RUNTIME_SRC) \
	  generated/paper_pr/paper_pr.c -lm -o $(BUILD)/paper_plan
	./$(BUILD)/paper_demo
	@echo
	./$(BUILD)/paper_plan

# A scene is derived again only when its file or the generator is newer than its
# C, and not even then when all of them are as committed (a fresh clone's file
# times say nothing): the staleness test keeps the checked-in C current.
GENERATOR := $(wildcard codegen/*.py codegen/*/*.py templates/*.j2)
generated/paper_pr/paper_pr.c: scenes/paper_pr.toml $(GENERATOR) | .venv/.base
	@if git rev-parse --is-inside-work-tree >/dev/null 2>&1 && \
	    git ls-files --error-unmatch $@ >/dev/null 2>&1 && \
	    test -z "$$(git status --porcelain -- scenes/paper_pr.toml codegen templates generated/paper_pr)"; then \
	  echo "generated/paper_pr: the checked-in C of the committed scene and generator, up to date"; \
	  touch $@ generated/paper_pr/paper_pr.h; \
	else echo "$(PY) -m contactgen generate --force scenes/paper_pr.toml"; \
	  $(PY) -m contactgen generate --force scenes/paper_pr.toml; fi

# Every test (CI runs this)
test: venv
	$(PY) -m pytest -q -n 2

# A source distribution and a wheel under $(DIST)/, the wheel built from the unpacked sdist
# (so the sdist is known to be complete); tests/test_packaging.py installs it in a fresh venv
DIST ?= dist
dist: venv
	rm -rf $(DIST) build/sdist && mkdir -p $(DIST) build/sdist
	$(PY) -c "from setuptools import build_meta as b; print(b.build_sdist('$(DIST)'))"
	tar -xzf $(DIST)/contactgen-*.tar.gz -C build/sdist
	$(PY) -m pip wheel -q --no-deps --no-build-isolation -w $(DIST) build/sdist/contactgen-*/
	@ls -l $(DIST)

# The quick subset
test-quick: venv
	$(PY) -m pytest -q -n 2 -m "not slow"

# Phase portraits like the paper's Fig 3 and 4 and a strip of snapshots (docs/figures/*.png)
figures: venv
	MPLBACKEND=Agg $(PY) examples/figures.py
	MPLBACKEND=Agg $(PY) examples/sim_figures.py

bench: venv
	$(PY) bench/bench.py
	$(PY) bench/bench_integrator.py
	$(PY) bench/bench_api.py
	$(PY) bench/bench_sim.py
	$(PY) bench/bench_track.py
	$(PY) bench/bench_track_api.py
	$(PY) bench/bench_robust.py
	$(PY) bench/bench_plan.py
	$(PY) bench/bench_ik.py
	$(PY) bench/bench_spline.py
	$(PY) bench/bench_limits.py
	$(PY) bench/bench_free_arm.py

# Cortex-M4F (and M33) builds under QEMU: docs/embedded.md
cross:
	$(MAKE) -f embedded/embedded.mk cross
qemu-test: venv
	$(MAKE) -f embedded/embedded.mk qemu-test PY=$(PY)
size: venv
	$(MAKE) -f embedded/embedded.mk size PY=$(PY)

# libFuzzer + ASan + UBSan on every public function of every generated scene
# and on the runtime.  A pattern rule replaces only the first % of each
# prerequisite (generated/%/%.c would name generated/paper_pr/%.c), so the
# scene's files are named through secondary expansion ($$*: the stem).
FUZZ_SECONDS ?= 600
FUZZ_SCENES  := $(filter-out runtime,$(notdir $(patsubst %/,%,$(dir $(wildcard generated/*/*.c)))))
FUZZ_CC      := clang -g -O1 -Wall -Wextra -Werror -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZERS      := $(addprefix build/fuzz/fuzz_,$(FUZZ_SCENES)) build/fuzz/fuzz_runtime build/fuzz/fuzz_runtime_f32
.SECONDEXPANSION:
$(addprefix build/fuzz/fuzz_,$(FUZZ_SCENES)): build/fuzz/fuzz_%: fuzz/fuzz_scene.c generated/$$*/$$*.c generated/$$*/$$*.h \
  generated/$$(subst _f32,,$$*)/$$(subst _f32,,$$*).c $(RUNTIME_SRC) $(RUNTIME_HDR)
	@mkdir -p build/fuzz
	$(FUZZ_CC) -DSCENE=$* -DSCENE_UPPER=$$(echo $* | tr a-z A-Z) -DSCENE_REAL=$(if $(findstring _f32,$*),float,double) \
	  -include generated/$*/$*.h -Iruntime fuzz/fuzz_scene.c generated/$*/$*.c $(RUNTIME_SRC) -lm -o $@

build/fuzz/fuzz_runtime: fuzz/fuzz_runtime.c $(RUNTIME_SRC) $(RUNTIME_HDR) generated/paper_pr/paper_pr.c generated/paper_pr/paper_pr.h
	@mkdir -p build/fuzz
	$(FUZZ_CC) -Iruntime -Igenerated/paper_pr fuzz/fuzz_runtime.c $(RUNTIME_SRC) generated/paper_pr/paper_pr.c -lm -o $@

build/fuzz/fuzz_runtime_f32: fuzz/fuzz_runtime.c $(RUNTIME_SRC) $(RUNTIME_HDR) generated/paper_pr_f32/paper_pr_f32.c generated/paper_pr_f32/paper_pr_f32.h \
  generated/paper_pr/paper_pr.c generated/paper_pr/paper_pr.h
	@mkdir -p build/fuzz
	$(FUZZ_CC) -DFUZZ_F32 -DCC_SINGLE -Iruntime -Igenerated/paper_pr_f32 fuzz/fuzz_runtime.c $(RUNTIME_SRC) \
	  generated/paper_pr_f32/paper_pr_f32.c -lm -o $@

# a short run of every fuzzer (FUZZ_RUNS inputs per scene; the runtime's
# inputs are whole plans, FUZZ_RUNS / 64 of them)
FUZZ_RUNS ?= 40000
fuzz: $(FUZZERS)
	for s in $(FUZZ_SCENES); do ./build/fuzz/fuzz_$$s -runs=$(FUZZ_RUNS) -seed=1 -artifact_prefix=build/fuzz/ || exit 1; done
	./build/fuzz/fuzz_runtime -runs=$$(( $(FUZZ_RUNS) / 64 + 1 )) -seed=1 -artifact_prefix=build/fuzz/
	./build/fuzz/fuzz_runtime_f32 -runs=$$(( $(FUZZ_RUNS) / 64 + 1 )) -seed=1 -artifact_prefix=build/fuzz/

# the long run: FUZZ_SECONDS per fuzzer; prints how many inputs each tried,
# and fails when one finds a failing input
fuzz-long: $(FUZZERS)
	@set -e; for s in $(FUZZ_SCENES) runtime runtime_f32; do mkdir -p build/fuzz/corpus_$$s; echo "fuzz_$$s:"; \
	  rc=0; ./build/fuzz/fuzz_$$s build/fuzz/corpus_$$s -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    -artifact_prefix=build/fuzz/ > build/fuzz/fuzz_$$s.log 2>&1 || rc=$$?; \
	  grep -E "number_of_executed_units|ERROR|property" build/fuzz/fuzz_$$s.log || true; \
	  if [ $$rc != 0 ]; then tail -20 build/fuzz/fuzz_$$s.log; exit $$rc; fi; done

clean:
	rm -rf $(BUILD)
