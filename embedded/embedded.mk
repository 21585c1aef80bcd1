# embedded/embedded.mk - cross build of the paper's scene (bounds + integrator
# + embedded/qemu_test.c) for Cortex-M4F, Cortex-M33 and RISC-V rv32imafc,
# run under QEMU.
# Call from the repository root:
#   make -f embedded/embedded.mk cross       # build every target
#   make -f embedded/embedded.mk qemu-test   # run under QEMU, compare with the host (pytest)
#   make -f embedded/embedded.mk size        # figures: flash/RAM, stack, heap, instructions
#   make -f embedded/embedded.mk qemu-run    # only run the target programs (FULL=1: every plan)
#   make -f embedded/embedded.mk fw          # the firmware example (-O2 and -Os)
#   make -f embedded/embedded.mk nomalloc-check   # a program calling malloc must not link
#   make -f embedded/embedded.mk profiles    # the firmware profiles (full, track, plan), run under QEMU
# Tools: gcc-arm-none-eabi picolibc-arm-none-eabi qemu-system-arm (Debian);
# for RISC-V gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf
# qemu-system-misc (its builds are skipped when the compiler is missing).
PY       ?= .venv/bin/python
HOSTCC   ?= gcc
XCC      ?= arm-none-eabi-gcc
RVCC     ?= riscv64-unknown-elf-gcc
QEMU     ?= qemu-system-arm
QEMU_RV  ?= qemu-system-riscv32
# Builds: f32 = float scene + float runtime (-DCC_SINGLE, when the runtime
# has it), mix = float scene + double runtime, f64 = double everything.
# PLANS_* (bit 2 case + mode) says which of the paper's plans each build runs,
# BUDGET_* caps a plan's bounds calls (0: no cap), so that every QEMU run stays
# within seconds; FULL=1 runs every plan on every target with no cap (about
# 30 s), in build/embedded/full.
ifeq ($(FULL),1)
OUT      := build/embedded/full
PLANS_m4f_f32 := 15
PLANS_m4f_mix := 15
PLANS_m4f_f64 := 7
PLANS_m33_f32 := 15
PLANS_m33_f64 := 1
PLANS_rv32_f32 := 15
BUDGET   := 0
else
OUT      := build/embedded
PLANS_m4f_f32 := 15
PLANS_m4f_mix := 4
PLANS_m4f_f64 := 1
PLANS_m33_f32 := 5
PLANS_m33_f64 := 0
PLANS_rv32_f32 := 5
BUDGET   := 500000
endif

# qemu -icount shift: 2^5 ns of guest time per instruction
ICOUNT   ?= 5
WARN     := -std=c99 -O2 -Wall -Wextra -pedantic -Wdouble-promotion -Wfloat-conversion -Werror
XFLAGS   := -ffunction-sections -fdata-sections --specs=picolibc.specs
INC      := -Iruntime -Igenerated/paper_pr -Igenerated/paper_pr_f32
# no heap: any reference to an allocator becomes an undefined __wrap_* symbol
NOHEAP   := -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free
# the float runtime, when runtime/cc_phase.h has it (else: double integrator)
CC_SINGLE_FLAG := -DCC_SINGLE

# (the QEMU machines QM_* are also in embedded/targets.py, for the tests and
# bench/bench_embedded.py: keep the two in step)
MCU_m4f  := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
MEM_m4f  := -Wl,--defsym=__flash=0x00000000 -Wl,--defsym=__flash_size=0x400000 \
            -Wl,--defsym=__ram=0x20000000 -Wl,--defsym=__ram_size=0x400000
QM_m4f   := -M mps2-an386 -cpu cortex-m4
MCU_m33  := -mcpu=cortex-m33 -mthumb -mfloat-abi=hard -mfpu=fpv5-sp-d16
MEM_m33  := -Wl,--defsym=__flash=0x10000000 -Wl,--defsym=__flash_size=0x200000 \
            -Wl,--defsym=__ram=0x38000000 -Wl,--defsym=__ram_size=0x200000
QM_m33   := -M mps2-an505 -cpu cortex-m33
# RISC-V rv32imafc (hardware single precision), QEMU's virt machine
MCU_rv32 := -march=rv32imafc -mabi=ilp32f
MEM_rv32 := -Wl,--defsym=__flash=0x80000000 -Wl,--defsym=__flash_size=0x200000 \
            -Wl,--defsym=__ram=0x80200000 -Wl,--defsym=__ram_size=0x200000
QM_rv32  := -M virt -cpu rv32 -bios none
# compiler per target
CC_m4f   := $(XCC)
CC_m33   := $(XCC)
CC_rv32  := $(RVCC)

# the scene-independent C (cone library, integrator): one object per file
RT_SRC    := $(sort $(wildcard runtime/cc_*.c))
RT_H      := $(sort $(wildcard runtime/cc_*.h))
# the float wrappers (cc_cone_f32.c, cc_scene_f32.c) #include their double file: every runtime .c is a dependency
RT_C     := $(wildcard runtime/cc_*.c)
RT_OBJ    := $(notdir $(RT_SRC:.c=.o))
SCENE_f32 := generated/paper_pr_f32/paper_pr_f32.c
SCENE_f64 := generated/paper_pr/paper_pr.c
SCENE_TEXT := $(SCENE_f64) $(SCENE_f64:.c=.h) # the float build compiles the double's text
DEF_f32   := -DEMB_F32 $(CC_SINGLE_FLAG)
DEF_f64   :=
SCENE_mix := $(SCENE_f32)
DEF_mix   := -DEMB_F32

# the RISC-V build only when its compiler, picolibc and QEMU are installed
RV_OK    := $(shell command -v $(QEMU_RV) >/dev/null 2>&1 && echo 'int x;' | \
              $(RVCC) -march=rv32imafc -mabi=ilp32f --specs=picolibc.specs -x c -c -o /dev/null - 2>/dev/null && echo 1)
BUILDS   := m4f_f32 m4f_mix m4f_f64 m33_f32 m33_f64 $(if $(RV_OK),rv32_f32)
ELFS     := $(foreach b,$(BUILDS),$(OUT)/$(b)/test.elf)
HOSTS    := $(OUT)/host_f32/test $(OUT)/host_mix/test $(OUT)/host_f64/test
FW_ELFS  := $(OUT)/fw_O2/fw.elf $(OUT)/fw_Os/fw.elf

.PHONY: fw cross host qemu-test qemu-run size nomalloc-check clean-embedded profiles profiles-run
.SECONDARY:

cross: $(ELFS) $(HOSTS) $(FW_ELFS)
fw: $(FW_ELFS)
host: $(HOSTS)

# ---- targets: one object per module (-fstack-usage, call graph), then link
# $(1) = m4f|m33|rv32, $(2) = f32|f64|mix
define XBUILD
$(OUT)/$(1)_$(2)/scene.o: $(SCENE_$(2)) $(SCENE_$(2):.c=.h) $(SCENE_TEXT) $(RT_H) embedded/embedded.mk | $(OUT)/$(1)_$(2)/.d
	$(CC_$(1)) $(MCU_$(1)) $(WARN) $(XFLAGS) $(INC) $(DEF_$(2)) -fstack-usage -fcallgraph-info=su -c $$< -o $$@
$(OUT)/$(1)_$(2)/cc_%.o: runtime/cc_%.c $(RT_H) $(RT_C) embedded/embedded.mk | $(OUT)/$(1)_$(2)/.d
	$(CC_$(1)) $(MCU_$(1)) $(WARN) $(XFLAGS) $(INC) $(DEF_$(2)) -fstack-usage -fcallgraph-info=su -c $$< -o $$@
$(OUT)/$(1)_$(2)/qemu_test.o: embedded/qemu_test.c embedded/embedded.mk $(RT_H) $(SCENE_$(2):.c=.h) $(OUT)/$(1)_$(2)/plans_$(PLANS_$(1)_$(2))_$(BUDGET) | $(OUT)/$(1)_$(2)/.d
	$(CC_$(1)) $(MCU_$(1)) $(WARN) $(XFLAGS) $(INC) $(DEF_$(2)) -DEMB_TARGET='"$(1)"' -DEMB_PLANS=$(PLANS_$(1)_$(2)) -DEMB_CALL_BUDGET=$(BUDGET) -fstack-usage -fcallgraph-info=su -c $$< -o $$@
$(OUT)/$(1)_$(2)/test.elf: $(OUT)/$(1)_$(2)/qemu_test.o $(OUT)/$(1)_$(2)/scene.o $(addprefix $(OUT)/$(1)_$(2)/,$(RT_OBJ))
	$(CC_$(1)) $(MCU_$(1)) $(XFLAGS) --oslib=semihost --crt0=semihost -DPICOLIBC_DOUBLE_PRINTF_SCANF \
	  $(MEM_$(1)) -Wl,--gc-sections $(NOHEAP) -Wl,-Map=$$@.map -o $$@ $$^ -lm
endef
$(foreach b,$(BUILDS),$(eval $(call XBUILD,$(firstword $(subst _, ,$(b))),$(lastword $(subst _, ,$(b))))))

# ---- the firmware example (float; no stdio): flash of bounds + integrator
FWC = $(XCC) $(MCU_m4f) $(WARN) -$(1) $(XFLAGS) $(INC) $(CC_SINGLE_FLAG) -fstack-usage -fcallgraph-info=su
define FWBUILD
$(OUT)/fw_$(1)/fw_example.o: embedded/fw_example.c $(RT_H) generated/paper_pr_f32/paper_pr_f32.h $(SCENE_TEXT) embedded/embedded.mk | $(OUT)/fw_$(1)/.d
	$(FWC) -c $$< -o $$@
$(OUT)/fw_$(1)/scene.o: $(SCENE_f32) generated/paper_pr_f32/paper_pr_f32.h $(SCENE_TEXT) $(RT_H) embedded/embedded.mk | $(OUT)/fw_$(1)/.d
	$(FWC) -c $$< -o $$@
$(OUT)/fw_$(1)/cc_%.o: runtime/cc_%.c $(RT_H) $(RT_C) embedded/embedded.mk | $(OUT)/fw_$(1)/.d
	$(FWC) -c $$< -o $$@
$(OUT)/fw_$(1)/fw.elf: $(OUT)/fw_$(1)/fw_example.o $(OUT)/fw_$(1)/scene.o $(addprefix $(OUT)/fw_$(1)/,$(RT_OBJ))
	$(XCC) $(MCU_m4f) $(XFLAGS) --oslib=semihost --crt0=semihost $(MEM_m4f) -Wl,--gc-sections $(NOHEAP) \
	  -Wl,-Map=$$@.map -o $$@ $$^ -lm
endef
$(foreach o,O2 Os,$(eval $(call FWBUILD,$(o))))

# ---- host builds (glibc): the double one is the reference
$(OUT)/host_%/test: embedded/qemu_test.c $(RT_SRC) $(RT_H) $(SCENE_f32) $(SCENE_f64) | $(OUT)/host_%/.d
	$(HOSTCC) $(WARN) $(INC) -DEMB_HOST $(DEF_$*) -o $@ embedded/qemu_test.c $(SCENE_$*) $(RT_SRC) -lm

# ---- firmware profiles (docs/embedded.md, "Firmware profiles"; runtime/cc_profile.h):
# embedded/profile_test.c, float, M4F, with the runtime and the scene built as
# each profile builds them (PDEF_*: the macro, PFLAGS_*: the library's
# optimisation, also given to the link: -flto; PSRC_*: its files; the test
# program itself is -O2 in every profile), run under QEMU; the host builds
# (gcc, clang) of the same macros beside them
PROFILES     := full track plan
PDEF_full    :=
PDEF_track   := -DCC_PROFILE_TRACK
PDEF_plan    := -DCC_PROFILE_PLAN
PFLAGS_full  := -O2
PFLAGS_track := -Os -flto
PFLAGS_plan  := -Os -flto -fno-inline
# the tracking firmware has no planner: its files leave cc_phase_plan*.c and cc_phase_size.c out
# (a call of cc_plan fails to link: undefined reference to cc_plan_left_out_by_CC_NO_PLANNER)
PSRC_full    := $(SCENE_f32) $(RT_SRC)
PSRC_track   := $(SCENE_f32) $(filter-out runtime/cc_phase_plan%.c runtime/cc_phase_size.c,$(RT_SRC))
PSRC_plan    := $(SCENE_f32) $(RT_SRC)
PWARN        := $(filter-out -O2,$(WARN))
HOSTCC2      ?= $(shell command -v clang >/dev/null 2>&1 && echo clang || echo $(HOSTCC))  # (gcc again where clang is missing)
# (test_norp.elf: the same program without its call of cc_replan, linked only for its size)
PROF_ELFS    := $(foreach p,$(PROFILES),$(OUT)/prof_$(p)/test.elf $(OUT)/prof_$(p)/test_norp.elf)
# (host_gcc_libm: the profile with libm's sin and cos, -DCC_COMPACT_TRIG=0: the full build's numbers to the bit)
PROF_HOSTS   := $(foreach p,$(PROFILES),$(OUT)/prof_$(p)/host_gcc $(OUT)/prof_$(p)/host_clang $(OUT)/prof_$(p)/host_gcc_libm)

define PROFBUILD
$(OUT)/prof_$(1)/profile_test.o: embedded/profile_test.c $(RT_H) $(SCENE_f32:.c=.h) $(SCENE_TEXT) embedded/embedded.mk | $(OUT)/prof_$(1)/.d
	$(XCC) $(MCU_m4f) $(WARN) $(XFLAGS) $(INC) -DCC_SINGLE $(PDEF_$(1)) -c $$< -o $$@
$(OUT)/prof_$(1)/lib.stamp: $(PSRC_$(1)) $(SCENE_f32:.c=.h) $(SCENE_TEXT) $(RT_H) $(RT_C) embedded/embedded.mk | $(OUT)/prof_$(1)/.d
	rm -f $(OUT)/prof_$(1)/lib_*.o
	set -e; for f in $(PSRC_$(1)); do b=$$$$(basename $$$$f .c); \
	  $(XCC) $(MCU_m4f) $(PWARN) $(PFLAGS_$(1)) $(XFLAGS) $(INC) -DCC_SINGLE $(PDEF_$(1)) -c $$$$f -o $(OUT)/prof_$(1)/lib_$$$$b.o; done
	touch $$@
$(OUT)/prof_$(1)/test.elf: $(OUT)/prof_$(1)/profile_test.o $(OUT)/prof_$(1)/lib.stamp
	$(XCC) $(MCU_m4f) $(XFLAGS) $(PFLAGS_$(1)) --oslib=semihost --crt0=semihost $(MEM_m4f) -Wl,--gc-sections $(NOHEAP) \
	  -Wl,-Map=$$@.map -o $$@ $(OUT)/prof_$(1)/profile_test.o $(OUT)/prof_$(1)/lib_*.o -lm
$(OUT)/prof_$(1)/profile_test_norp.o: embedded/profile_test.c $(RT_H) $(SCENE_f32:.c=.h) $(SCENE_TEXT) embedded/embedded.mk | $(OUT)/prof_$(1)/.d
	$(XCC) $(MCU_m4f) $(WARN) $(XFLAGS) $(INC) -DCC_SINGLE $(PDEF_$(1)) -DPT_NO_REPLAN -c $$< -o $$@
$(OUT)/prof_$(1)/test_norp.elf: $(OUT)/prof_$(1)/profile_test_norp.o $(OUT)/prof_$(1)/lib.stamp
	$(XCC) $(MCU_m4f) $(XFLAGS) $(PFLAGS_$(1)) --oslib=semihost --crt0=semihost $(MEM_m4f) -Wl,--gc-sections $(NOHEAP) \
	  -Wl,-Map=$$@.map -o $$@ $(OUT)/prof_$(1)/profile_test_norp.o $(OUT)/prof_$(1)/lib_*.o -lm
$(OUT)/prof_$(1)/host_gcc: embedded/profile_test.c $(PSRC_$(1)) $(RT_H) $(RT_C) embedded/embedded.mk | $(OUT)/prof_$(1)/.d
	$(HOSTCC) $(WARN) $(INC) -DEMB_HOST -DCC_SINGLE $(PDEF_$(1)) -o $$@ embedded/profile_test.c $(PSRC_$(1)) -lm
$(OUT)/prof_$(1)/host_clang: embedded/profile_test.c $(PSRC_$(1)) $(RT_H) $(RT_C) embedded/embedded.mk | $(OUT)/prof_$(1)/.d
	$(HOSTCC2) $(WARN) $(INC) -DEMB_HOST -DCC_SINGLE $(PDEF_$(1)) -o $$@ embedded/profile_test.c $(PSRC_$(1)) -lm
$(OUT)/prof_$(1)/host_gcc_libm: embedded/profile_test.c $(PSRC_$(1)) $(RT_H) $(RT_C) embedded/embedded.mk | $(OUT)/prof_$(1)/.d
	$(HOSTCC) $(WARN) $(INC) -DEMB_HOST -DCC_SINGLE $(PDEF_$(1)) -DCC_COMPACT_TRIG=0 -o $$@ embedded/profile_test.c $(PSRC_$(1)) -lm
endef
$(foreach p,$(PROFILES),$(eval $(call PROFBUILD,$(p))))

# build every profile (target and host) and run it: prof_*/qemu.out, host_gcc.out, host_clang.out
profiles: $(PROF_ELFS) $(PROF_HOSTS)
	@set -e; for p in $(PROFILES); do d=$(OUT)/prof_$$p; rc=0; \
	  timeout -k 2 120 $(QEMU) $(QM_m4f) -display none -monitor none -serial none \
	    -chardev stdio,id=sh0 -semihosting-config enable=on,target=native,chardev=sh0 \
	    -kernel $$d/test.elf > $$d/qemu.out || rc=$$?; \
	  $$d/host_gcc > $$d/host_gcc.out; $$d/host_clang > $$d/host_clang.out; $$d/host_gcc_libm > $$d/host_gcc_libm.out; \
	  echo "profile $$p: QEMU exit status $$rc, $$(tail -1 $$d/qemu.out)"; test $$rc = 0; done

$(OUT)/%/.d:
	mkdir -p $(dir $@) && touch $@

# stamp: rebuild qemu_test.o when its plan mask or budget changes
$(foreach b,$(BUILDS),$(OUT)/$(b)/plans_$(PLANS_$(b))_$(BUDGET)):
	@mkdir -p $(dir $@) && rm -f $(dir $@)plans_* && touch $@

# ---- run every Cortex-M build under QEMU (semihosting), keep the output
qemu-run: $(ELFS)
	@set -e; for b in $(BUILDS); do t=$${b%_*}; \
	  case $$t in m4f) qm="$(QM_m4f)"; q=$(QEMU);; m33) qm="$(QM_m33)"; q=$(QEMU);; rv32) qm="$(QM_rv32)"; q=$(QEMU_RV);; esac; \
	  rc=0; timeout -k 2 60 $$q $$qm -display none -monitor none -serial none \
	    -chardev stdio,id=sh0 -semihosting-config enable=on,target=native,chardev=sh0 \
	    -icount shift=$(ICOUNT) -kernel $(OUT)/$$b/test.elf > $(OUT)/$$b/qemu.out || rc=$$?; \
	  echo "$$b: exit status $$rc, $$(grep -c '^P' $(OUT)/$$b/qemu.out) bound points, $$(grep -c '^R' $(OUT)/$$b/qemu.out) plans"; \
	  test $$rc = 0; done

# run and compare with the host's double run
qemu-test: cross qemu-run
	$(PY) -m pytest -q tests/test_embedded.py

# the link must fail when a module allocates
nomalloc-check: | $(OUT)/nomalloc/.d
	@printf '#include <stdlib.h>\nint main(void){ void *p = malloc(8); free(p); return p == 0; }\n' > $(OUT)/nomalloc/uses_malloc.c
	@if $(XCC) $(MCU_m4f) $(XFLAGS) --oslib=semihost --crt0=semihost $(MEM_m4f) $(NOHEAP) \
	    -o $(OUT)/nomalloc/uses_malloc.elf $(OUT)/nomalloc/uses_malloc.c 2> $(OUT)/nomalloc/link.err; then \
	  echo "nomalloc-check: FAILED (a program calling malloc linked)"; exit 1; \
	else echo "nomalloc-check: ok (malloc is refused: $$(grep -o 'undefined reference to .__wrap_malloc.' $(OUT)/nomalloc/link.err | head -1))"; fi

size: cross profiles
	$(PY) bench/bench_embedded.py
	$(PY) embedded/profiles.py

clean-embedded:
	rm -rf $(OUT)
