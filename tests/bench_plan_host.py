"""bench/bench_plan.c built and run on the host (gcc, -DBP_HOST) with every runtime file and the
paper's scene in float or double: the shared build of tests/test_plan_cost.py and
tests/test_plan_skip.py."""

import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WARN = "-std=c99 -O2 -Wall -Wextra -pedantic -Wdouble-promotion -Wfloat-conversion -Werror".split()


def run(exe, prec, defs=()):
    """Build bench/bench_plan.c as exe (prec "f32" or "f64", extra -D options defs), run it, return
    its output"""
    rt = sorted(
        os.path.join(ROOT, "runtime", f)
        for f in os.listdir(os.path.join(ROOT, "runtime"))
        if f.startswith("cc_") and f.endswith(".c")
    )
    scene = "generated/paper_pr_f32/paper_pr_f32.c" if prec == "f32" else "generated/paper_pr/paper_pr.c"
    flags = (["-DBP_F32", "-DCC_SINGLE"] if prec == "f32" else []) + list(defs)
    subprocess.run(
        ["gcc"]
        + WARN
        + ["-Iruntime", "-Igenerated/paper_pr", "-Igenerated/paper_pr_f32", "-DBP_HOST"]
        + flags
        + ["-o", exe, "bench/bench_plan.c", scene]
        + rt
        + ["-lm"],
        cwd=ROOT,
        check=True,
    )
    return subprocess.run([exe], cwd=ROOT, check=True, capture_output=True, text=True).stdout
