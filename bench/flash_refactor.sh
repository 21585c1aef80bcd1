#!/bin/sh
# Flash of the same programs before and after the cone library (issue 12 item 5,
# like for like): 8502d36 is the base of the branch that moved the facets, the
# interval and the glue into runtime/ (cone12, merged at 16b540e), 3b9b542 its
# last commit; no feature came between them.  Later issues' features (the
# force cap's LP, the margins, the optimal retreat, the warm start) are in
# neither, so `make size` of main measures them too and is not this comparison.
# For each revision, in a temporary worktree: the float firmware example
# (embedded/fw_example.c, -O2 and -Os) and the M4F float test program, their
# text + data (arm-none-eabi-size), and the test program's "scene + runtime +
# libm" as bench/bench_embedded.py of that revision counts it.
# Usage: sh bench/flash_refactor.sh [BEFORE AFTER] (from the root; about 2 minutes).
set -e
PY=${PY:-$(pwd)/.venv/bin/python}
A=${1:-8502d36}
B=${2:-3b9b542}
T=$(mktemp -d)
trap 'for r in "$A" "$B"; do git worktree remove --force "$T/$r" 2>/dev/null || true; done; rm -rf "$T"' EXIT
printf '%-10s %10s %10s %12s %22s\n' revision "fw -O2" "fw -Os" "test prog" "scene+runtime+libm"
for r in "$A" "$B"; do
  git worktree add -q --detach "$T/$r" "$r"
  (
    cd "$T/$r"
    make -s -f embedded/embedded.mk fw build/embedded/m4f_f32/test.elf PY="$PY" >"$T/$r.log" 2>&1
    sz() { arm-none-eabi-size "$1" | awk 'NR == 2 { print $1 + $2 }'; }
    lib=$(PYTHONPATH=. "$PY" bench/bench_embedded.py 2>/dev/null |
          awk '/^   m4f_f32:/ { on = 1 } on && /scene\+(integrator|runtime)\+libm/ { print $3; exit }')
    printf '%-10s %10s %10s %12s %22s\n' "$r" "$(sz build/embedded/fw_O2/fw.elf)" \
      "$(sz build/embedded/fw_Os/fw.elf)" "$(sz build/embedded/m4f_f32/test.elf)" "$lib"
  )
done
