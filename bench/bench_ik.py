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

Usage: .venv/bin/python bench/bench_ik.py
"""

import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NPTS = 1000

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
    subprocess.run(
        [sys.executable, "-m", "contactgen", "generate", "--quiet", "--out", str(tmp / "gen"), str(f)],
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


def main():
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        rows = [
            ("paper_rr (closed form)", ROOT / "generated" / "paper_rr", "paper_rr", False),
            ("paper_rr (ik = numeric)", numeric_variant(tmp), "paper_rr_num", True),
            ("block_3r (numeric, no closed form)", ROOT / "generated" / "block_3r", "block_3r", True),
        ]
        print(f"instructions per call (callgrind, gcc -O2, {NPTS} points over the range)")
        print(f"{'scene':38s} {'bounds_prepared':>16s} {'path':>10s} {'ik_path seeded':>15s}")
        for label, d, name, ik in rows:
            exe = build(tmp, d, name, ik)
            b, p = count(tmp, exe, "run_bounds"), count(tmp, exe, "run_path")
            sd = f"{count(tmp, exe, 'run_seeded'):15,.0f}" if ik else f"{'-':>15s}"
            print(f"{label:38s} {b:16,.0f} {p:10,.0f} {sd}")


if __name__ == "__main__":
    main()
