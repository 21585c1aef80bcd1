"""Cost of numeric inverse kinematics (codegen/derive/numik.py) against the closed form on the same scene.

paper_rr (its RR arm has the law-of-cosines closed form) is generated again with
`[path] ik = "numeric"` (prefix paper_rr_num) into a temporary directory; both builds are compiled
with gcc -O2 and counted with valgrind --tool=callgrind (instructions per call, repeatable; the
calls alone: --toggle-collect), over NPTS points s evenly spaced on the range:
- NAME_bounds_prepared (mode paper, s_dot = 0.5): the bounds read the object-side terms in both
  builds; the numeric build also solves the arm (its reach: DOMAIN where it cannot);
- NAME_path: q, q', q'' (numeric: the continuation from the start of the range, every call);
- NAME_ik_path seeded with the previous point's solution (numeric only: what a controller that
  keeps its last solution pays).
scenes/block_3r.toml (no closed form) is counted too, from generated/block_3r.

The same calls are counted on the Cortex-M4F in float under QEMU (bench/bench_ik.c: the float twins
of the three scenes, `generate --both` into the temporary directory, and the float runtime,
cross-compiled with embedded/embedded.mk's flags; SysTick under -icount, calibrated on a loop of known
length, as bench/bench_plan.py). The float twin has no NAME_ik_path: the seeded loop does its work
(prepare, the seeded solve, the tau and finiteness checks) on the twin's static NAME_path_ik.
The ratio column is numeric / closed form on paper_rr: bounds_prepared against bounds_prepared,
path against path, ik_path seeded against the closed form's path.

Usage: .venv/bin/python bench/bench_ik.py [--host-only]
"""

import re
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NPTS = 1000
sys.path.insert(0, str(ROOT / "embedded"))
from targets import M4F_LINK, M4F_MCU, NO_HEAP, qemu_cmd  # noqa: E402

WARN = "-std=c99 -O2 -Wall -Wextra -pedantic -Wdouble-promotion -Wfloat-conversion -Werror".split()

DRIVER = r"""
#include <stdio.h>
#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F(x) CAT(CAT(SCENE, _), x)
#define NPTS %(npts)d

__attribute__((noinline)) double run_bounds(const F(prepared) *pp, const double *s, int n)
{
    F(interval) iv[3];
    double acc = 0.0;
    int i, k;
    for (i = 0; i < n; ++i) {
        if (F(bounds_prepared)(pp, 0, s[i], 0.5, iv, &k) == 0) {
            acc += iv[0].lo + iv[k - 1].hi;
        }
    }
    return acc;
}

__attribute__((noinline)) double run_path(const F(params) *p, const double *s, int n)
{
    double q[NQ], dq[NQ], ddq[NQ], acc = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        if (F(path)(p, s[i], q, dq, ddq) == 0) {
            acc += q[NQ - 1] + dq[NQ - 1] + ddq[NQ - 1];
        }
    }
    return acc;
}

#ifdef IK
__attribute__((noinline)) double run_seeded(const F(params) *p, const double *s, int n, double *seed)
{
    double q[NQ], dq[NQ], ddq[NQ], acc = 0.0;
    int i, j;
    for (i = 0; i < n; ++i) {
        if (F(ik_path)(p, s[i], seed, q, dq, ddq) == 0) {
            acc += q[NQ - 1] + dq[NQ - 1] + ddq[NQ - 1];
            for (j = 0; j < NQR; ++j) {
                seed[j] = q[NQ - NQR + j];
            }
        }
    }
    return acc;
}
#endif

int main(void)
{
    F(params) p;
    F(prepared) pp;
    double s[NPTS], lo, hi, acc = 0.0, q[NQ], dq[NQ], ddq[NQ];
    int i;
    F(default_params)(&p);
    F(prepare)(&p, &pp);
    F(range)(&p, &lo, &hi);
    for (i = 0; i < NPTS; ++i) {
        s[i] = lo + (hi - lo) * (i + 0.5) / NPTS;
    }
    acc += run_bounds(&pp, s, NPTS);
    acc += run_path(&p, s, NPTS);
#ifdef IK
    {
        double seed[NQR];
        F(path)(&p, s[0], q, dq, ddq);
        for (i = 0; i < NQR; ++i) {
            seed[i] = q[NQ - NQR + i];
        }
        acc += run_seeded(&p, s, NPTS, seed);
    }
#endif
    printf("%%.17g\n", acc);
    return 0;
}
"""


def numeric_variant(tmp):
    text = (ROOT / "scenes" / "paper_rr.toml").read_text()
    text = re.sub(r'^name = "[^"]*"', 'name = "paper_rr_num"', text, count=1, flags=re.M)
    text = re.sub(r"^\[path\]$", '[path]\nik = "numeric"', text, count=1, flags=re.M)
    f = tmp / "paper_rr_num.toml"
    f.write_text(text)
    scenes = [str(ROOT / "scenes" / "paper_rr.toml"), str(ROOT / "scenes" / "block_3r.toml"), str(f)]
    subprocess.run(
        [sys.executable, "-m", "contactgen", "generate", "--quiet", "--both", "--out", str(tmp / "gen")] + scenes,
        check=True,
        cwd=ROOT,
    )
    return tmp / "gen" / "paper_rr_num"


def build(tmp, d, name, ik):
    nq = int(re.search(rf"#define {name.upper()}_NQ (\d+)", (d / f"{name}.h").read_text()).group(1))
    nqr = int(re.search(rf"#define {name.upper()}_NQ_R (\d+)", (d / f"{name}.h").read_text()).group(1))
    src = tmp / f"drv_{name}.c"
    src.write_text(DRIVER % {"npts": NPTS})
    exe = tmp / f"drv_{name}"
    runtime = sorted(str(f) for f in (ROOT / "runtime").glob("cc_*.c") if not f.name.endswith("_f32.c"))
    cmd = (
        [
            "gcc",
            "-std=c99",
            "-O2",
            f"-DSCENE={name}",
            f"-DNQ={nq}",
            f"-DNQR={nqr}",
            "-include",
            str(d / f"{name}.h"),
            f"-I{ROOT / 'runtime'}",
            f"-I{d}",
            str(src),
            str(d / f"{name}.c"),
        ]
        + runtime
        + ["-lm", "-o", str(exe)]
    )
    if ik:
        cmd.insert(2, "-DIK")
    subprocess.run(cmd, check=True)
    return exe


def count(tmp, exe, fn):
    out = tmp / f"cg.{exe.name}.{fn}"
    r = subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", f"--toggle-collect={fn}", str(exe)],
        capture_output=True,
        text=True,
    )
    for line in r.stderr.splitlines():
        if "Collected" in line:
            return int(line.split()[-1]) / NPTS
    raise RuntimeError(r.stderr[-500:])


def m4f_build(tmp, name, ik, npts=NPTS):
    """bench/bench_ik.c with the float twin tmp/gen/NAME_f32 and the float runtime, for the M4F"""
    twin = tmp / "gen" / f"{name}_f32"
    defs = [f"-DSCENE={name}_f32", f"-DSCENE_UPPER={name.upper()}_F32", f"-DBASE={name}", f"-DNPTS={npts}"]
    defs += [f'-DSCENE_C="{name}_f32.c"', "-DCC_SINGLE"]
    if ik:
        text = (tmp / "gen" / name / f"{name}.c").read_text()
        body = text[text.index(f"int {name}_ik_path(") :]
        nbuf = re.search(r"cc_real tau\[(\d+)\];", body).group(1)
        ntau = re.search(r"i < (\d+); \+\+i\) \{\s*st = tau\[i\]", body).group(1)
        defs += ["-DIK", f"-DNTAU={ntau}", f"-DNTAU_BUF={nbuf}"]
    elf = tmp / f"m4f_{name}_{npts}.elf"
    runtime = sorted(str(f) for f in (ROOT / "runtime").glob("cc_*.c"))
    cmd = ["arm-none-eabi-gcc"] + M4F_MCU + WARN + M4F_LINK + NO_HEAP + defs + [f"-I{ROOT / 'runtime'}", f"-I{twin}"]
    subprocess.run(cmd + ["-o", str(elf), str(ROOT / "bench" / "bench_ik.c")] + runtime + ["-lm"], check=True)
    return elf


def hexd(h):
    return struct.unpack(">d", bytes.fromhex(h))[0]


def m4f_count(elf, npts=NPTS, extra=()):
    """{loop: (instructions per call, calls with status 0)}: 0 bounds_prepared, 1 path, 2 ik seeded"""
    r = subprocess.run(qemu_cmd("m4f_f32", str(elf), timeout=600) + list(extra), capture_output=True, text=True)
    if r.returncode != 0 or "END 0" not in r.stdout:
        sys.exit(f"bench_ik: {elf.name} failed under QEMU (status {r.returncode}): {r.stderr.strip()[-300:]}")
    calib, loops = None, {}
    for line in r.stdout.splitlines():
        f = line.split()
        if f[0] == "C":
            calib = hexd(f[2]) / float(f[3])
        elif f[0] == "L":
            loops[int(f[1])] = (hexd(f[2]) / calib / npts, int(f[3]))
    return loops


def trace_check(tmp, name="paper_rr_num", npts=20):
    """The SysTick figures against an exact count: QEMU -singlestep -d exec,nochain logs one line per
    executed instruction; count the lines from each loop's entry until the PC is back in main."""
    elf = m4f_build(tmp, name, True, npts)
    log = tmp / "trace.log"
    loops = m4f_count(elf, npts, ["-singlestep", "-d", "exec,nochain", "-D", str(log)])
    syms = {}
    for line in subprocess.run(
        ["arm-none-eabi-nm", "-S", str(elf)], capture_output=True, text=True
    ).stdout.splitlines():
        f = line.split()
        if len(f) == 4:
            syms[f[3].split(".")[0]] = (int(f[0], 16), int(f[1], 16))
    pcs = [int(ln.split("[")[1].split("/")[1], 16) for ln in log.open() if ln.startswith("Trace")]
    m0, msz = syms["main"]
    print(f"check ({name}, {npts} points): instructions per call, SysTick under -icount against the exact trace")
    for k, fn in enumerate(["run_bounds", "run_path", "run_seeded"]):
        i = j = pcs.index(syms[fn][0])
        while not m0 <= pcs[j] < m0 + msz:
            j += 1
        print(f"  {fn:12s} SysTick {loops[k][0]:10,.1f}  trace {(j - i) / npts:10,.1f}")


def fmt(x, width):
    return f"{x:{width},.0f}" if x is not None else f"{'-':>{width}s}"


def table(rows):
    """rows: (label, name, {call: (host Ir, M4F instructions, M4F calls with status 0)})"""
    closed = rows[0][2]
    ref = {"bounds_prepared": "bounds_prepared", "path": "path", "ik_path seeded": "path"}
    print(f"instructions per call, {NPTS} points over the range (host: callgrind Ir, gcc -O2, double;")
    print("M4F: QEMU -icount SysTick, arm-none-eabi-gcc -O2, float); ratio: numeric / closed form on paper_rr")
    print(
        f"{'scene':36s} {'call':16s} {'host Ir':>10s} {'M4F insn':>10s} {'M4F ok':>7s} {'ratio host':>11s} {'ratio M4F':>10s}"
    )
    for label, name, calls in rows:
        for call, (host, m4f, ok) in calls.items():
            rh = rm = "-"
            if name == "paper_rr_num":
                rh = f"{host / closed[ref[call]][0]:.1f}"
                rm = f"{m4f / closed[ref[call]][1]:.1f}" if m4f is not None else "-"
            oks = f"{ok}/{NPTS}" if ok is not None else "-"
            print(f"{label:36s} {call:16s} {fmt(host, 10)} {fmt(m4f, 10)} {oks:>7s} {rh:>11s} {rm:>10s}")


def main():
    host_only = "--host-only" in sys.argv[1:]
    missing = [x for x in ("arm-none-eabi-gcc", "qemu-system-arm") if not shutil.which(x)]
    if missing and not host_only:
        print(f"bench_ik: {', '.join(missing)} not found: the M4F figures are left out (host only)")
        host_only = True
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        rows = [
            ("paper_rr (closed form)", ROOT / "generated" / "paper_rr", "paper_rr", False),
            ("paper_rr (ik = numeric)", numeric_variant(tmp), "paper_rr_num", True),
            ("block_3r (numeric, no closed form)", ROOT / "generated" / "block_3r", "block_3r", True),
        ]
        out = []
        for label, d, name, ik in rows:
            exe = build(tmp, d, name, ik)
            m4f = {} if host_only else m4f_count(m4f_build(tmp, name, ik))
            names = ["bounds_prepared", "path"] + (["ik_path seeded"] if ik else [])
            fns = ["run_bounds", "run_path", "run_seeded"]
            calls = {}
            for i, call in enumerate(names):
                m, ok = m4f.get(i, (None, None))
                calls[call] = (count(tmp, exe, fns[i]), m, ok)
            out.append((label, name, calls))
        table(out)
        if not host_only:
            trace_check(tmp)


if __name__ == "__main__":
    main()
