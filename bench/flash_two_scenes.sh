#!/bin/sh
# Flash of one float scene against two in one Cortex-M4F program (issue 12 item 5):
# each program calls NAME_f32_prepare, NAME_f32_bounds_cached and NAME_f32_controls of
# paper_pr_f32 (and squeeze_f32, generated here into a temporary directory), linked
# with the scene, cone, LP and scene libraries and libm (-O2, --gc-sections); the text
# of an empty main is subtracted.  Usage: sh bench/flash_two_scenes.sh (from the root).
set -e
PY=${PY:-.venv/bin/python}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
$PY -m contactgen generate --single -q --out "$T" scenes/squeeze.toml
cat > "$T/zero.c" <<'C'
int main(void) { return 0; }
C
for n in one two; do
  {
    echo '#include "paper_pr_f32.h"'
    [ $n = two ] && echo '#include "squeeze_f32.h"'
    echo 'int main(void) { int n, st = 0; cc_bounds_cache c1 = { 0 }, c2 = { 0 };'
    for s in paper_pr_f32 squeeze_f32; do
      [ $n = one ] && [ $s = squeeze_f32 ] && continue
      U=$(echo $s | tr a-z A-Z)
      echo "  { ${s}_params p; ${s}_prepared pp; ${s}_interval iv[${U}_MAX_INTERVALS];"
      echo "    float q[${U}_NQ_R], dq[${U}_NQ_R], ddq[${U}_NQ_R];"
      echo "    st |= ${s}_default_params(&p); st |= ${s}_prepare(&p, &pp);"
      echo "    st |= ${s}_bounds_cached(&pp, $( [ $s = paper_pr_f32 ] && echo '&c1' || echo '&c2'), 0, 0.5f, 0.5f, iv, &n);"
      echo "    st |= ${s}_controls(&p, 0.5f, 0.5f, 0.1f, q, dq, ddq); }"
    done
    echo '  (void)c2; return st; }'
  } > "$T/$n.c"
done
CC="arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 --specs=picolibc.specs
    --oslib=semihost --crt0=semihost -std=c99 -O2 -ffunction-sections -fdata-sections -Wl,--gc-sections
    -DCC_SINGLE -Iruntime -Igenerated/paper_pr_f32 -I$T/squeeze_f32
    -Wl,--defsym=__flash=0x00000000 -Wl,--defsym=__flash_size=0x400000
    -Wl,--defsym=__ram=0x20000000 -Wl,--defsym=__ram_size=0x400000"
RT="$(ls runtime/cc_cone*.c | tr "\n" " ") runtime/cc_lp.c runtime/cc_lp_f32.c runtime/cc_scene.c runtime/cc_scene_f32.c"
$CC "$T/zero.c" -lm -o "$T/zero.elf"
$CC "$T/one.c" generated/paper_pr_f32/paper_pr_f32.c $RT -lm -o "$T/one.elf"
$CC "$T/two.c" generated/paper_pr_f32/paper_pr_f32.c "$T/squeeze_f32/squeeze_f32.c" $RT -lm -o "$T/two.elf"
text() { arm-none-eabi-size "$1" | awk 'NR == 2 { print $1 + $2 }'; }
z=$(text "$T/zero.elf"); o=$(($(text "$T/one.elf") - z)); w=$(($(text "$T/two.elf") - z))
echo "M4F f32, -O2: one scene (paper_pr) $o bytes; two (paper_pr + squeeze) $w bytes:" \
     "the second adds $((w - o)) ($(awk "BEGIN { printf \"%.2f\", $w / $o }") times one)"
