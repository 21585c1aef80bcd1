"""Instructions per tick of the tracking controller (runtime/cc_track.h): `make bench`.

bench/bench_track.c plans fig3 (consistent mode, dt = 1 ms), then runs cc_track_tick at 1 kHz
over the plan with the scene's prepared bounds and its controls as callbacks:
  * host (x86-64, double): callgrind's Ir inside cc_track_tick (callees included), with
    GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2 as bench/bench.py;
  * Cortex-M4F (float scene + float runtime, -O2) under qemu-system-arm -icount shift=5:
    SysTick around each tick, scaled by the calibration on a 2-instruction loop
    (docs/embedded.md, "Instructions"): mean and largest tick, the ticks above the aim,
    and the parts (cc_eval, one bounds call, one controls call, the controller with
    trivial callbacks).
The same run with the controllable-set table attached (N = 200, built from the plan with
cc_track_table_grid / cc_track_table_build, its build timed too).
Aim (issue 22): at most 5,000 instructions per tick on the M4F, one bounds check included.
Also written to build/bench/track.txt.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "bench"
sys.path.insert(0, str(ROOT / "embedded"))
from targets import M4F_LINK, M4F_MCU, NO_HEAP, arm_missing, qemu_cmd  # noqa: E402

GLIBC = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-FMA,-AVX2")
RUNTIME = [str(p) for p in sorted((ROOT / "runtime").glob("cc_*.c"))]
WARN = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Wdouble-promotion", "-Wfloat-conversion", "-Werror"]
INC = ["-Iruntime", "-Igenerated/paper_pr", "-Igenerated/paper_pr_f32"]
AIM = 5000
LINES = []


def say(s=""):
    print(s)
    LINES.append(s)


def run(cmd, **kw):
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, **kw)


def parse(text):
    return {f[1]: f[2:] for f in (line.split() for line in text.splitlines()) if len(f) > 1 and f[0] == "T"}


def host():
    exe = OUT / "track_host"
    r = run(
        ["gcc"]
        + WARN
        + INC
        + ["bench/bench_track.c", "generated/paper_pr/paper_pr.c"]
        + RUNTIME
        + ["-lm", "-o", str(exe)]
    )
    if r.returncode != 0:
        return say("host build failed:\n" + r.stderr)
    d = parse(run([str(exe)]).stdout)
    if shutil.which("valgrind") is None:
        return say("host: valgrind not installed (apt-get install valgrind): no instruction count")
    n, nt, nt1, ir = int(d["ticks"][0]), int(d["ttick0_sum"][1]), int(d["ttick1_sum"][1]), {}
    for fn in ("bt_tick_scene", "bt_tick_toy", "bt_tick_table", "bt_tick_table_prep", "bt_table_build"):
        cg = OUT / f"track_{fn}.cg"
        r = run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={cg}", f"--toggle-collect={fn}", str(exe)],
            env=GLIBC,
        )
        ir[fn] = next((int(x.split()[-1]) for x in r.stderr.splitlines() if "Collected" in x), 0)
    say(
        f"host x86-64, double (callgrind Ir per cc_track_tick, callees included), fig3, {n} ticks: "
        f"{ir['bt_tick_scene'] / n:.0f} with the scene's callbacks, {ir['bt_tick_toy'] / n:.0f} with trivial ones; "
        f"with the table ({nt} ticks): {ir['bt_tick_table'] / nt:.0f}, and the prepared controls "
        f"(NAME_cc_controls_prepared, {nt1} ticks): {ir['bt_tick_table_prep'] / nt1:.0f}"
    )
    calls, npts = int(d["table_status"][1]), int(d["table_status"][2])
    say(
        f"  table build (cc_track_table_build, {npts} points, {calls} bounds calls): {ir['bt_table_build']} Ir, "
        f"{ir['bt_table_build'] / npts:.0f} per point"
    )


def m4f():
    miss = arm_missing(("qemu-system-arm",))
    if miss:
        return say(
            f"M4F: skipped, missing {', '.join(miss)} (apt-get install gcc-arm-none-eabi "
            "picolibc-arm-none-eabi qemu-system-arm)"
        )
    elf = OUT / "track_m4f.elf"
    r = run(
        ["arm-none-eabi-gcc"]
        + M4F_MCU
        + WARN
        + M4F_LINK
        + NO_HEAP
        + INC
        + ["-DBT_F32", "-DBT_TARGET", "-DCC_SINGLE", "bench/bench_track.c", "generated/paper_pr_f32/paper_pr_f32.c"]
        + RUNTIME
        + ["-lm", "-o", str(elf)]
    )
    if r.returncode != 0:
        return say("M4F build failed:\n" + r.stderr)
    r = run(qemu_cmd("m4f_f32", str(elf), timeout=120))
    d = parse(r.stdout)
    if r.returncode != 0 or "calib" not in d:
        return say(f"M4F run failed (exit {r.returncode}):\n{r.stdout}{r.stderr}")
    scale = int(d["calib"][1]) / int(d["calib"][0])
    ov = int(d["overhead"][0])

    def per(key):
        return (int(d[key][0]) / int(d[key][1]) - ov) * scale

    n = int(d["ticks"][0])
    mx, _, nover = d["tick_max"]
    say(f"Cortex-M4F, float, -O2 (QEMU mps2-an386, -icount shift=5, SysTick x {scale:.4g}), fig3, {n} ticks:")
    say(
        f"  tick (bounds_prepared + controls callbacks): mean {per('tick_sum'):.0f}, "
        f"largest {(int(mx) - ov) * scale:.0f}, {nover} of {n} ticks above {AIM} (aim: at most {AIM})"
    )
    for v, what in ((0, "controls"), (1, "controls_prepared")):
        tmx, tover, tclip = d[f"ttick{v}_max"]
        nt = int(d[f"ttick{v}_sum"][1])
        say(
            f"  tick with the table (N = {int(d['table_status'][2]) - 1}, bounds_prepared + {what}): mean "
            f"{per(f'ttick{v}_sum'):.0f}, largest {(int(tmx) - ov) * scale:.0f}, {tover} of {nt} ticks above "
            f"{AIM}, {tclip} ticks clipped"
        )
    calls = int(d["table_status"][1])
    say(f"  table build: {(int(d['table_build'][0]) - ov) * scale:.0f} instructions, {calls} bounds calls")
    say(
        f"  parts: cc_eval {per('eval_sum'):.0f}, one bounds call {per('bounds_sum'):.0f}, "
        f"one controls call {per('controls_sum'):.0f}, one prepared controls call {per('pcontrols_sum'):.0f}"
    )
    say(
        f"  the controller with trivial callbacks (filter, prediction, rate law, cc_eval, checks): {per('own_sum'):.0f}"
    )
    st_, out_ = d["stack_state"]
    say(f"  sizeof(cc_track_state) {st_} bytes, sizeof(cc_track_out) {out_} bytes (float)")


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    say("== tracking controller (runtime/cc_track.c): instructions per tick ==")
    host()
    m4f()
    (OUT / "track.txt").write_text("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
