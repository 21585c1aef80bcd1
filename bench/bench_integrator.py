"""Benchmark of the phase-plane integrator (printed figures, not a timed test).

In one run, for the paper's scene (generated/paper_pr):
- the whole time-scaling of a case (default fig3: h = 0.3 l, 0.7 -> pi/2 at
  rest) by cc_plan in compiled C (-O2; a small driver embedded below):
  median wall time of repeated plans, the number of steps;
- toppra 0.6.10 on the same constraint (u1, u2, u3 of paper_pr_phase and the
  F_A rows of paper_pr_cone(+1) as a linear constraint, |s''| <= Theta; the
  seidel solver), its grid refined until its duration is within 0.1 % of the
  C's (equal accuracy): median wall time of repeats, with the constraint
  arrays precomputed outside the timed region (toppra's solver only; this
  favours toppra) and, for reference, including their evaluation;
- the ratio of the two wall times;
- callgrind instructions of cc_plan (--toggle-collect=cc_plan, inclusive,
  bounds callback included), per integration step and per bounds call, with
  GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2 (repeatable counts).

Run: .venv/bin/python bench/bench_integrator.py [--case 0|1] [--mode 0|1] [--dt 1e-3]
Aim (issue): at least 100 times faster than toppra at equal accuracy.
"""

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
GEN = ROOT / "generated" / "paper_pr"
RUNTIME = ROOT / "runtime"
GLIBC = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-FMA,-AVX2")

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "cc_phase.h"
#include "paper_pr.h"

#define NK 65536
#define NW 262144
#define NREP 1001

typedef struct { const paper_pr_cc_ctx *inner; long *calls; } count_ctx;

static int counting_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const count_ctx *c = (const count_ctx *)ctx;
    ++*c->calls;
    return paper_pr_cc_bounds(c->inner, s, sd, lohi, n);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    static cc_knot traj[NK], work[NW];
    static double t[NREP];
    int reps = argc > 1 ? atoi(argv[1]) : 51, icase = argc > 2 ? atoi(argv[2]) : 0;
    int mode = argc > 3 ? atoi(argv[3]) : 0, r, st = 0;
    double dt = argc > 4 ? atof(argv[4]) : 1e-3, start[2], goal[2], smin, smax;
    int retreat = argc > 5 ? atoi(argv[5]) : CC_RETREAT_ALWAYS;
    int cached = argc > 6 ? atoi(argv[6]) : 0;   /* 1: the prepared adaptor */
    long calls = 0;
    paper_pr_params p;
    paper_pr_prepared pp;
    paper_pr_cc_pctx cctx2;
    paper_pr_cc_ctx ctx;
    count_ctx cctx;
    cc_config cfg;
    cc_result res;
    if (reps < 1) reps = 1;
    if (reps > NREP) reps = NREP;
    if (paper_pr_case(icase, &p, start, goal) != 0 || paper_pr_range(&p, &smin, &smax) != 0) return 2;
    if (paper_pr_prepare(&p, &pp) != 0) return 2;
    ctx.p = &p; ctx.mode = mode;
    cctx2.pp = &pp; cctx2.mode = mode;
    cctx.inner = &ctx; cctx.calls = &calls;
    if (cc_config_default(&cfg, smin, smax, dt) != CC_OK) return 2;
    cfg.allow_retreat = retreat;
    /* one counted run */
    st = cc_plan(&cfg, counting_bounds, &cctx, start[0], start[1], goal[0], goal[1],
                 traj, NK, work, NW, &res);
    if (st != CC_OK) { printf("status %d\nbounds_calls %ld\n", st, calls); return reps > 1; }
    printf("duration %.9f\nknots %d\nswitches %d\nbounds_calls %ld\n", res.duration, res.n_knots,
           res.n_switch, calls);
    for (r = 0; r < reps; ++r) {
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        if (cached)
            st |= cc_plan(&cfg, paper_pr_cc_bounds_prepared, &cctx2, start[0], start[1], goal[0], goal[1],
                          traj, NK, work, NW, &res);
        else
            st |= cc_plan(&cfg, paper_pr_cc_bounds, &ctx, start[0], start[1], goal[0], goal[1],
                          traj, NK, work, NW, &res);
        clock_gettime(CLOCK_MONOTONIC, &b);
        t[r] = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
    }
    qsort(t, (size_t)reps, sizeof t[0], cmp);
    printf("median_s %.9e\nmin_s %.9e\ntimed_duration %.17e\ntimed_knots %d\n", t[reps / 2], t[0],
           res.duration, res.n_knots);
    return st;
}
"""


def build_driver(tmp, defines=()):
    src = Path(tmp) / "bench_cc_plan.c"
    src.write_text(DRIVER)
    exe = Path(tmp) / ("bench_cc_plan" + "".join("_" + d.replace("=", "") for d in defines))
    cmd = [
        "gcc",
        "-std=c99",
        "-O2",
        "-g",
        "-Wall",
        "-Wextra",
        "-pedantic",
        "-Werror",
        *["-D" + d for d in defines],
        "-I",
        str(RUNTIME),
        "-I",
        str(GEN),
        str(src),
        *[str(p) for p in sorted(RUNTIME.glob("cc_*.c"))],
        str(GEN / "paper_pr.c"),
        "-o",
        str(exe),
        "-lm",
    ]
    subprocess.run(cmd, check=True)
    return exe


def parse(out):
    return {k: float(v) for k, v in re.findall(r"^(\w+) (\S+)$", out, flags=re.M)}


# toppra time-scales monotone motions only: the ratio compares it with
# cc_plan's monotone class (CC_RETREAT_IF_STUCK = 1: on fig3 the direct
# plan).  The default CC_RETREAT_ALWAYS also checks that no retreat is faster
# (docs/integrator.md); its figures are printed as well.
RETREAT_NEVER, RETREAT_IF_STUCK, RETREAT_ALWAYS = 0, 1, 2


def run_c(exe, reps, case, mode, dt, retreat=RETREAT_IF_STUCK, cached=0):
    out = subprocess.run(
        [str(exe), str(reps), str(case), str(mode), repr(dt), str(retreat), str(cached)],
        capture_output=True,
        text=True,
        check=reps > 1,
    ).stdout
    return parse(out)


def calls_table(exe, dt):
    """bounds calls per plan for fig3 and fig4 in both modes and the three
    settings of allow_retreat (a plan on a microcontroller must stay
    affordable: what the optimal search costs against the direct plan)"""
    print("bounds calls per plan (dt = %g s; NEVER: the direct plan only; a failed plan's status in brackets):" % dt)
    print("  %-22s %16s %16s %16s %8s" % ("case", "NEVER", "IF_STUCK", "ALWAYS", "ALWAYS/IF_STUCK"))
    for case, name in ((0, "fig3"), (1, "fig4")):
        for mode, mname in ((0, "paper"), (1, "consistent")):
            row = []
            for r in (RETREAT_NEVER, RETREAT_IF_STUCK, RETREAT_ALWAYS):
                o = run_c(exe, 1, case, mode, dt, r)
                row.append((int(o["bounds_calls"]), int(o.get("status", 0))))
            cells = ["%d%s" % (c, " [%d]" % st if st else "") for c, st in row]
            print("  %-22s %16s %16s %16s %8.2f" % ("%s %s" % (name, mname), *cells, row[2][0] / row[1][0]))


def kinks_cost(exe, exe0, dt, reps):
    """what the kink cuts (CC_PHASE_KINKS, the default in double) cost: the
    bounds calls per plan and fig3's median wall time, with and without,
    in this run"""
    print(
        'kink cuts (docs/integrator.md, "Kinks"): bounds calls per plan with the default '
        "CC_RETREAT_ALWAYS, on / off (-DCC_PHASE_KINKS=0), and the duration:"
    )
    for case, name in ((0, "fig3"), (1, "fig4")):
        for mode, mname in ((0, "paper"), (1, "consistent")):
            on = run_c(exe, 1, case, mode, dt, RETREAT_ALWAYS)
            off = run_c(exe0, 1, case, mode, dt, RETREAT_ALWAYS)
            print(
                "  %-18s %8d / %8d (%+.1f %%); T %.9f / %.9f s"
                % (
                    "%s %s" % (name, mname),
                    on["bounds_calls"],
                    off["bounds_calls"],
                    100 * (on["bounds_calls"] / off["bounds_calls"] - 1),
                    on["duration"],
                    off["duration"],
                )
            )
    on = run_c(exe, reps, 0, 0, dt, RETREAT_ALWAYS)
    off = run_c(exe0, reps, 0, 0, dt, RETREAT_ALWAYS)
    print(
        "  fig3 paper wall time median %.1f / %.1f us (%.2f times; wall time on a shared machine is noisy)"
        % (1e6 * on["median_s"], 1e6 * off["median_s"], on["median_s"] / off["median_s"])
    )
    with tempfile.TemporaryDirectory() as tmp:
        for case, mode, name in ((0, 0, "fig3 paper"), (1, 1, "fig4 consistent")):
            i1 = callgrind(exe, case, mode, dt, tmp, retreat=RETREAT_ALWAYS)
            i0 = callgrind(exe0, case, mode, dt, tmp, retreat=RETREAT_ALWAYS)
            if i1 is not None:
                print("  %s callgrind instructions per plan %.4g / %.4g (%.2f times)" % (name, i1, i0, i1 / i0))


def callgrind(exe, case, mode, dt, tmp, fn="cc_plan", retreat=RETREAT_IF_STUCK):
    if shutil.which("valgrind") is None:
        return None
    outf = Path(tmp) / ("callgrind.%s.out" % fn)
    subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            "--toggle-collect=%s" % fn,
            "--callgrind-out-file=%s" % outf,
            str(exe),
            "1",
            str(case),
            str(mode),
            repr(dt),
            str(retreat),
        ],
        env=GLIBC,
        capture_output=True,
        text=True,
        check=True,
    )
    txt = outf.read_text()
    m = re.search(r"^summary:\s+(\d+)", txt, flags=re.M) or re.search(r"^totals:\s+(\d+)", txt, flags=re.M)
    total = int(m.group(1))
    # two cc_plan calls are collected (the counted run and the timed one)
    return total / 2


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", type=int, default=0)
    ap.add_argument("--mode", type=int, default=0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--reps", type=int, default=101)
    ap.add_argument("--toppra-reps", type=int, default=5)
    a = ap.parse_args()
    if a.case != 0:
        print("note: only fig3 (case 0) is a single s_dot >= 0 segment that toppra can time-scale")
    from integrator_harness import get_lib, toppra_rows, toppra_run

    L = get_lib()
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_driver(tmp)
        C = run_c(exe, a.reps, a.case, a.mode, a.dt)
        CA = run_c(exe, a.reps, a.case, a.mode, a.dt, RETREAT_ALWAYS)
        CC = run_c(exe, a.reps, a.case, a.mode, a.dt, RETREAT_IF_STUCK, cached=1)
        CAC = run_c(exe, a.reps, a.case, a.mode, a.dt, RETREAT_ALWAYS, cached=1)
        ir = callgrind(exe, a.case, a.mode, a.dt, tmp)
        ir_b = callgrind(exe, a.case, a.mode, a.dt, tmp, fn="paper_pr_cc_bounds")
        ir_a = callgrind(exe, a.case, a.mode, a.dt, tmp, retreat=RETREAT_ALWAYS)
        calls_table(exe, a.dt)
        kinks_cost(exe, build_driver(tmp, ["CC_PHASE_KINKS=0"]), a.dt, a.reps)
    steps = C["knots"] - 1 - C["switches"]  # knots minus the duplicated ones at switches
    T_c = C["duration"]
    print(
        "cc_plan (compiled C, -O2), case %d, mode %d, dt = %g s, allow_retreat = CC_RETREAT_IF_STUCK "
        "(monotone plans, as toppra's):" % (a.case, a.mode, a.dt)
    )
    print(
        "  duration %.9f s; %d knots (%d steps), %d switches, %d bounds calls (%.1f per step)"
        % (T_c, C["knots"], steps, C["switches"], C["bounds_calls"], C["bounds_calls"] / steps)
    )
    print("  wall time: median %.1f us (min %.1f us) over %d plans" % (1e6 * C["median_s"], 1e6 * C["min_s"], a.reps))
    print(
        "  with the default CC_RETREAT_ALWAYS (also checks every retreat): duration %.9f s, %d bounds "
        "calls, wall time median %.1f us" % (CA["duration"], CA["bounds_calls"], 1e6 * CA["median_s"])
    )
    same = all(
        x["timed_duration"] == y["timed_duration"] and x["timed_knots"] == y["timed_knots"]
        for x, y in ((C, CC), (CA, CAC))
    )
    print(
        "  through the prepared adaptor (paper_pr_cc_bounds_prepared; the same duration to the bit "
        "and the same knots: %s): wall time median %.1f us (IF_STUCK), %.1f us (ALWAYS)"
        % ("yes" if same else "NO", 1e6 * CC["median_s"], 1e6 * CAC["median_s"])
    )
    if ir is not None:
        print(
            "  callgrind (GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2): %.0f instructions per plan, "
            "%.0f per step, %.0f per bounds call (bounds callback included)" % (ir, ir / steps, ir / C["bounds_calls"])
        )
        print(
            "  of which the generated bounds (paper_pr_cc_bounds) %.0f per step; the integrator itself "
            "%.0f per step" % (ir_b / steps, (ir - ir_b) / steps)
        )
        print(
            "  callgrind with CC_RETREAT_ALWAYS: %.0f instructions per plan (%.2f times IF_STUCK)" % (ir_a, ir_a / ir)
        )
    try:
        import toppra  # noqa: F401
    except ImportError:
        print("toppra not installed")
        return
    case = L.paper_case(a.case, a.mode)
    s0, s1 = case["start"][0], case["goal"][0]
    rows, NFA = toppra_rows(L, case)
    Theta = case["p"].Theta
    n = 801
    print("toppra (seidel), same constraint, grid refined to 0.1 % of the C's duration:")
    n_ok_below = n
    while True:
        T_t, el = toppra_run(rows, NFA, Theta, s0, s1, n)
        rel = (T_t - T_c) / T_c if T_t is not None else float("nan")
        print("  N = %6d: duration %.6f s (%+.3f %%), %.3f s" % (n, T_t, 100 * rel, el))
        if T_t is not None and abs(rel) <= 1e-3:
            break
        if n > 400000:
            print("  not converged")
            return
        n_ok_below = n
        n = 2 * n - 1
    # the smallest grid (to ~3 %) within 0.1 %: bisect between the last two
    lo, hi = n_ok_below, n
    while hi - lo > 0.03 * hi:
        mid = (lo + hi) // 2
        T_m, el = toppra_run(rows, NFA, Theta, s0, s1, mid)
        rel = (T_m - T_c) / T_c
        print("  N = %6d: duration %.6f s (%+.3f %%), %.3f s" % (mid, T_m, 100 * rel, el))
        if abs(rel) <= 1e-3:
            hi = mid
        else:
            lo = mid
    n = hi
    tt = [toppra_run(rows, NFA, Theta, s0, s1, n)[1] for _ in range(a.toppra_reps)]
    tt_all = [toppra_run(rows, NFA, Theta, s0, s1, n, pre=False)[1] for _ in range(max(1, a.toppra_reps // 2))]
    med_t, med_all = statistics.median(tt), statistics.median(tt_all)
    print(
        "  N = %d: wall time median %.3f s (solver only, %d repeats); %.3f s with the constraint "
        "rows evaluated through cffi" % (n, med_t, a.toppra_reps, med_all)
    )
    ratio = med_t / C["median_s"]
    print(
        "ratio toppra / cc_plan wall time at equal accuracy (0.1 %%), like for like (the monotone class "
        "toppra solves: CC_RETREAT_IF_STUCK, on fig3 the direct plan): %.0f (aim >= 100: %s)"
        % (ratio, "met" if ratio >= 100 else "NOT met")
    )
    ratio_a = med_t / CA["median_s"]
    print(
        "ratio toppra / cc_plan with the default CC_RETREAT_ALWAYS (which also proves that no retreat is "
        "faster, a larger class than toppra's): %.0f (aim >= 100: %s)"
        % (ratio_a, "met" if ratio_a >= 100 else "NOT met")
    )
    print(
        "the same two ratios through the prepared adaptor: %.0f and %.0f"
        % (med_t / CC["median_s"], med_t / CAC["median_s"])
    )


if __name__ == "__main__":
    main()
