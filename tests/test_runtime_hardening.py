"""The runtime's hardening (issue 9, items 7-10), each checked by a C driver
built with clang under AddressSanitizer and UndefinedBehaviorSanitizer
(-fno-sanitize-recover=all: any overflow or undefined behaviour aborts):

- cc_resample passes its capacity nq_r to the controls callback, and the
  generated adaptor NAME_cc_controls refuses any nq_r but NAME_NQ_R;
- cc_plan returns OK only with knots that integrate each other and are
  admissible, and CC_COARSE_DT ("lower dt") otherwise;
- buffers that are too short end the plan promptly with CC_MAX_STEPS, and
  inconsistent settings are refused up front with CC_BAD_ARG;
- `make fuzz` builds and runs every fuzzer from a clean build directory;
- cc_plan_size (issue 10 item 5) gives the least buffers: enough for the
  same plan, one knot less of either is CC_MAX_STEPS.

The expected numbers come from the scene (its bounds, called from Python
through the test harness) and from the exact motion, not from the runtime.
"""

import os
import shutil
import subprocess

import numpy as np
import pytest

from integrator_harness import CC_STATUS, PAPER_DIR, ROOT, RUNTIME, RUNTIME_SRCS, get_lib, paper_available

pytestmark = pytest.mark.skipif(not paper_available(), reason="generated/paper_pr not present")

SAN = [
    "clang",
    "-std=c99",
    "-g",
    "-O1",
    "-Wall",
    "-Wextra",
    "-pedantic",
    "-Werror",
    "-fsanitize=address,undefined",
    "-fno-sanitize-recover=all",
    "-fno-omit-frame-pointer",
]

DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cc_phase.h"
#include "paper_pr.h"

/* counts the bounds calls of a plan */
typedef struct { const paper_pr_cc_ctx *inner; long *calls; } count_ctx;
static int counted(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const count_ctx *c = (const count_ctx *)ctx;
    ++*c->calls;
    return paper_pr_cc_bounds(c->inner, s, sd, lohi, n);
}

typedef struct { paper_pr_params p; paper_pr_cc_ctx in; count_ctx cc; long calls; double a[2], b[2]; cc_config cfg; } setup;

static int set_up(setup *S, int icase, int mode, double dt)
{
    double s0, s1;
    if (paper_pr_case(icase, &S->p, S->a, S->b) != 0 || paper_pr_range(&S->p, &s0, &s1) != 0) return -1;
    S->in.p = &S->p; S->in.mode = mode;
    S->calls = 0; S->cc.inner = &S->in; S->cc.calls = &S->calls;
    return cc_config_default(&S->cfg, s0, s1, dt);
}

/* buffers of exactly the capacity asked for, so that ASan sees any write past them */
static int plan(setup *S, int tcap, int wcap, cc_knot **traj, cc_result *res)
{
    cc_knot *work = (cc_knot *)malloc(sizeof(cc_knot) * (size_t)wcap);
    int st;
    *traj = (cc_knot *)malloc(sizeof(cc_knot) * (size_t)tcap);
    if (!work || !*traj) return -1;
    st = cc_plan(&S->cfg, counted, &S->cc, S->a[0], S->a[1], S->b[0], S->b[1], *traj, tcap, work, wcap, res);
    free(work);
    return st;
}

static void print_plan(int st, const cc_result *r, long calls)
{
    int i;
    printf("%d %.6f %d %ld %d %.17g %.17g %d", st, (double)r->duration, r->n_knots, calls, r->phase,
           (double)r->fail_s, (double)r->fail_sd, r->n_switch);
    for (i = 0; i < r->n_switch; ++i) printf(" %d %.6f %.6f %.6f", r->sw[i].kind, r->sw[i].t, r->sw[i].s, r->sw[i].sd);
    printf("\n");
}

int main(int argc, char **argv)
{
    setup S;
    cc_result res;
    cc_knot *traj = NULL;
    int st, i;
    if (argc < 2) return 2;
    if (!strcmp(argv[1], "plan") && argc == 8) {           /* plan CASE MODE DT TCAP WCAP KNOTS(0/1) */
        if (set_up(&S, atoi(argv[2]), atoi(argv[3]), atof(argv[4])) != CC_OK) return 3;
        st = plan(&S, atoi(argv[5]), atoi(argv[6]), &traj, &res);
        print_plan(st, &res, S.calls);
        for (i = 0; atoi(argv[7]) && st == CC_OK && i < res.n_knots; ++i)
            printf("K %.17g %.17g %.17g %.17g\n", traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd);
        free(traj);
        return 0;
    }
    if (!strcmp(argv[1], "curve") && argc == 5) {          /* curve CASE DT T_END: the forward max curve */
        cc_knot kn[64];
        int n = 0;
        if (set_up(&S, atoi(argv[2]), 0, atof(argv[3])) != CC_OK) return 3;
        st = cc_integrate(&S.cfg, counted, &S.cc, 1, CC_POLICY_MAX, 0.0, S.a[0], S.a[1], atof(argv[4]), 1, kn, 64, &n, &res);
        printf("%d %d\n", st, n);
        for (i = 0; i < n; ++i) printf("K %.17g %.17g %.17g %.17g\n", kn[i].t, kn[i].s, kn[i].sd, kn[i].sdd);
        return 0;
    }
    if (!strcmp(argv[1], "resample") && argc == 3) {       /* resample NQ_R: fig3 at dt = 5 ms, 20 ms period */
        int nq = atoi(argv[2]), ns = -1, cap = 200;
        cc_knot *smp = (cc_knot *)malloc(sizeof(cc_knot) * (size_t)cap);
        double *q = (double *)malloc(sizeof(double) * (size_t)(cap * nq)), *dq = (double *)malloc(sizeof(double) * (size_t)(cap * nq)),
               *ddq = (double *)malloc(sizeof(double) * (size_t)(cap * nq));
        if (set_up(&S, 0, 0, 5e-3) != CC_OK || !smp || !q || !dq || !ddq) return 3;
        st = plan(&S, 4000, 8000, &traj, &res);
        if (st == CC_OK)
            st = cc_resample(traj, res.n_knots, 0.02, paper_pr_cc_controls, &S.in, nq, smp, q, dq, ddq, cap, &ns);
        printf("%d %d", st, ns);
        for (i = 0; st == CC_OK && i < nq; ++i)
            printf(" %.17g %.17g %.17g", q[(ns / 2) * nq + i], dq[(ns / 2) * nq + i], ddq[(ns / 2) * nq + i]);
        printf("\n");
        free(smp); free(q); free(dq); free(ddq); free(traj);
        return 0;
    }
    if (!strcmp(argv[1], "size") && argc == 5) {           /* size CASE MODE DT: cc_plan_size */
        cc_problem pb;
        int tn = 0, wn = 0;
        cc_knot *bt = (cc_knot *)malloc(sizeof(cc_knot) * 20000), *bw = (cc_knot *)malloc(sizeof(cc_knot) * 40000);
        if (set_up(&S, atoi(argv[2]), atoi(argv[3]), atof(argv[4])) != CC_OK || !bt || !bw) return 3;
        pb.cfg = &S.cfg; pb.bf = counted; pb.ctx = &S.cc;
        pb.s_start = S.a[0]; pb.sd_start = S.a[1]; pb.s_goal = S.b[0]; pb.sd_goal = S.b[1];
        st = cc_plan_size(&pb, bt, 20000, bw, 40000, &tn, &wn);
        printf("%d %d %d\n", st, tn, wn);
        free(bt); free(bw);
        return 0;
    }
    if (!strcmp(argv[1], "cfg") && argc == 4) {            /* cfg FIELD VALUE: one setting changed */
        const char *f = argv[2];
        double v = !strcmp(argv[3], "nan") ? (double)NAN : !strcmp(argv[3], "inf") ? (double)INFINITY : atof(argv[3]);
        int st0;
        if (set_up(&S, 0, 0, 1e-3) != CC_OK) return 3;
        st0 = -1;
        if (!strcmp(f, "dt")) { S.cfg.dt = v; st0 = cc_config_default(&S.cfg, S.cfg.s_min, S.cfg.s_max, v); S.cfg.dt = v; }
        else if (!strcmp(f, "mvc_ds")) S.cfg.mvc_ds = v;
        else if (!strcmp(f, "sd_cap")) S.cfg.sd_cap = v;
        else if (!strcmp(f, "rest_eps")) S.cfg.rest_eps = v;
        else if (!strcmp(f, "retreat_stride")) S.cfg.retreat_stride = (int)v;
        else if (!strcmp(f, "max_switch_search")) S.cfg.max_switch_search = (int)v;
        else if (!strcmp(f, "allow_retreat")) S.cfg.allow_retreat = (int)v;
        else if (!strcmp(f, "retreat_probes")) S.cfg.retreat_probes = (int)v;
        else if (!strcmp(f, "retreat_tol")) S.cfg.retreat_tol = v;
        else if (!strcmp(f, "policy")) S.cfg.policy = (int)v;
        else if (!strcmp(f, "sdd_margin")) S.cfg.sdd_margin = v;
        else if (!strcmp(f, "sdd_margin_frac")) S.cfg.sdd_margin_frac = v;
        else if (!strcmp(f, "domain")) st0 = cc_config_default(&S.cfg, 1e9, 1e9 + v, 1e-3);  /* width v at |s| = 1e9 */
        else return 4;
        st = plan(&S, 4000, 8000, &traj, &res);
        printf("%d %d %ld\n", st0, st, S.calls);
        free(traj);
        return 0;
    }
    return 2;
}
"""


@pytest.fixture(scope="module")
def drv(tmp_path_factory):
    if shutil.which("clang") is None:
        pytest.skip("clang not installed")
    d = tmp_path_factory.mktemp("rt_hardening")
    (d / "drv.c").write_text(DRIVER)
    exe = d / "drv"
    r = subprocess.run(
        SAN
        + ["-I", RUNTIME, "-I", PAPER_DIR, str(d / "drv.c")]
        + RUNTIME_SRCS
        + [os.path.join(PAPER_DIR, "paper_pr.c"), "-lm", "-o", str(exe)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return exe


def run(exe, *args):
    r = subprocess.run([str(exe)] + [str(a) for a in args], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (args, r.returncode, r.stderr[-3000:])
    return r.stdout


def plan(exe, case, mode, dt, tcap=20000, wcap=40000, knots=False):
    out = run(exe, "plan", case, mode, repr(dt), tcap, wcap, int(knots)).splitlines()
    f = out[0].split()
    r = dict(
        st=int(f[0]),
        duration=float(f[1]),
        n=int(f[2]),
        calls=int(f[3]),
        phase=int(f[4]),
        fail_s=float(f[5]),
        fail_sd=float(f[6]),
        n_switch=int(f[7]),
        sw=[tuple(map(float, f[8 + 4 * i : 12 + 4 * i])) for i in range(int(f[7]))],
    )
    K = np.array([[float(x) for x in l.split()[1:]] for l in out[1:] if l.startswith("K ")]).reshape(-1, 4)
    return r, K


def hermite_mismatch(K, dt):
    """per interval: |s1 - s0 - integral of the s_dot Hermite| over the travel of
    a full step at the interval's speeds (the rule of cc_phase.h, here in numpy)"""
    t, s, sd, sdd = K.T
    h = np.diff(t)
    q = h / 2 * (sd[:-1] + sd[1:]) + h**2 / 12 * (sdd[:-1] - sdd[1:])
    scale = dt / 2 * (abs(sd[:-1]) + abs(sd[1:])) + dt**2 / 12 * (abs(sdd[:-1]) + abs(sdd[1:]))
    return np.abs(np.diff(s) - q) / scale


# ------------------------------------------------------------------ item 7
def test_resample_passes_the_capacity_and_the_adaptor_refuses_a_mismatch(drv):
    """With buffers of exactly cap * nq_r values (heap, so ASan sees a write
    past them), nq_r = 1 or 3 against the scene's NQ_R = 2 gives CC_BAD_ARG
    (it used to write 2 values per sample into room for 1 and return OK);
    nq_r = 2 gives the scene's commands: at the middle sample they equal
    paper_pr_controls called from Python at that sample's state."""
    for nq in (1, 3):
        st, ns = map(int, run(drv, "resample", nq).split()[:2])
        assert st == CC_STATUS["BAD_ARG"], (nq, st)
    f = run(drv, "resample", 2).split()
    assert int(f[0]) == 0 and int(f[1]) > 50, f
    L = get_lib()
    # the same plan and sample through the harness, then the scene's controls directly
    c = L.paper_case(0, 0)
    st, arr, res, traj = L.plan(
        L.config(c["s_min"], c["s_max"], 5e-3),
        L.lib.pp_bounds,
        c["ctx"],
        c["start"][0],
        c["start"][1],
        c["goal"][0],
        c["goal"][1],
    )
    assert st == 0
    st, S, _ = L.resample(traj, res.n_knots, 0.02)
    assert st == 0 and S.shape[0] == int(f[1])
    k = S[int(f[1]) // 2]
    q = L.ffi.new("double[2]"), L.ffi.new("double[2]"), L.ffi.new("double[2]")
    assert L.lib.paper_pr_controls(c["p"], k[1], k[2], k[3], *q) == 0
    got = [float(x) for x in f[2:8]]
    want = [q[j][i] for i in range(2) for j in range(3)]
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


# ------------------------------------------------------------------ item 8
def test_coarse_dt_gives_coarse_dt_not_a_self_contradicting_plan(drv):
    """fig3 at dt = 0.3 s used to give OK with 1.79 s (the right answer is
    1.513 s), at dt = 1 s OK with 3.03 s; both are now CC_COARSE_DT, in both
    modes.  Independent evidence that such steps contradict themselves: the
    forward curve from rest at dt = 1 s keeps s at 0.7 while s_dot goes to 20,
    whereas the exact motion under s'' = 20 moves s by 20 t^2 / 2 = 10 by then
    (the numpy rule below finds the step 0.77 off; the runtime's limit is 0.1)."""
    for dt in (0.3, 1.0):
        for mode in (0, 1):
            r, _ = plan(drv, 0, mode, dt)
            assert r["st"] == CC_STATUS["COARSE_DT"], (dt, mode, r)
            assert r["n"] == 0 and r["n_switch"] == 0
    out = run(drv, "curve", 0, 1.0, 1.0).splitlines()
    K = np.array([[float(x) for x in l.split()[1:]] for l in out[1:]])
    assert K[1, 1] == pytest.approx(0.7, abs=1e-12) and K[1, 2] == pytest.approx(20.0)
    assert hermite_mismatch(K[:2], 1.0)[0] > 0.5


@pytest.mark.parametrize("dt", [2e-3, 5e-3, 0.02, 0.05, 0.2])
def test_every_ok_plan_integrates_and_is_admissible(drv, dt):
    """Whatever dt, an OK plan's knots satisfy the stated rule (checked here in
    numpy) and are admissible for the scene's bounds (called from Python)."""
    L = get_lib()
    for case in (0, 1):
        for mode in (0, 1):
            r, K = plan(drv, case, mode, dt, knots=True)
            if r["st"] != 0:
                assert r["st"] in (CC_STATUS["COARSE_DT"], CC_STATUS["NO_RETREAT"]), (case, mode, dt, r)
                continue
            assert np.max(hermite_mismatch(K, dt)) <= 0.1, (case, mode, dt)
            c = L.paper_case(case, mode)
            for i, (t, s, sd, sdd) in enumerate(K):
                if i + 1 < len(K) and not K[i + 1, 0] > t:
                    continue  # a left limit (jump or switch)
                side = np.sign(sd) or np.sign(K[i + 1, 2] if i + 1 < len(K) else K[i - 1, 2]) or 1
                st, iv = L.paper_bounds(c, s, sd if sd != 0 else side * 1e-9)
                assert st == 0 and any(lo - 1e-9 <= sdd <= hi + 1e-9 for lo, hi in iv), (case, mode, dt, i, iv, sdd)


def test_paper_plans_at_1ms_are_unchanged(drv):
    """The durations and switch points of the README's make demo output (dt = 1 ms; fig4 with the
    optimal retreat of issue 11, before it 0.785927 and 1.109536 s; fig4
    consistent 1.052834 s before the kink cuts)."""
    want = {(0, 0): 1.512842, (0, 1): 1.512842, (1, 0): 0.715507, (1, 1): 1.052833}
    for (case, mode), T in want.items():
        r, _ = plan(drv, case, mode, 1e-3)
        assert r["st"] == 0 and r["duration"] == T, (case, mode, r)
    r, _ = plan(drv, 1, 0, 1e-3)
    assert [sw[0] for sw in r["sw"]] == [4, 5, 1]
    # the two-pass retreat search (issue 23) brakes 1e-6 s later on the flat optimum: the same duration
    assert r["sw"][2][1:] == (0.607208, 1.45351, 2.165973)


# ------------------------------------------------------------------ item 9
@pytest.mark.parametrize("case,mode", [(0, 0), (1, 0), (1, 1)], ids=["fig3", "fig4-paper", "fig4-consistent"])
def test_short_buffers_end_promptly_with_max_steps(drv, case, mode):
    """Every work_cap and traj_cap below what the plan needs ends with
    CC_MAX_STEPS, with no more bounds calls than the whole plan takes (fig3
    with work_cap 2000 used to take 14.5 million calls, 4 s, and end with
    CC_NO_RETREAT); with enough, the same plan."""
    full, _ = plan(drv, case, mode, 1e-3)
    assert full["st"] == 0
    for wcap in (8, 50, 500, 1000, 1500, 2000, 2500):
        r, _ = plan(drv, case, mode, 1e-3, wcap=wcap)
        if r["st"] == 0:
            assert r["duration"] == full["duration"] and r["sw"] == full["sw"], (wcap, r)
            continue
        assert r["st"] == CC_STATUS["MAX_STEPS"], (wcap, r)
        assert r["calls"] <= full["calls"], (wcap, r["calls"], full["calls"])
    for tcap in (8, 100, full["n"] // 2, full["n"] - 1):
        r, _ = plan(drv, case, mode, 1e-3, tcap=tcap)
        assert r["st"] == CC_STATUS["MAX_STEPS"] and r["calls"] <= full["calls"], (tcap, r)


@pytest.mark.parametrize(
    "field,value",
    [
        ("mvc_ds", 0),
        ("mvc_ds", -1e-3),
        ("mvc_ds", "nan"),
        ("mvc_ds", "inf"),
        ("mvc_ds", 1e-17),
        ("sd_cap", 0),
        ("sd_cap", "inf"),
        ("sd_cap", 1e-10),
        ("sd_cap", "nan"),
        ("rest_eps", 0),
        ("rest_eps", -1e-9),
        ("rest_eps", "nan"),
        ("rest_eps", 0.01),
        ("retreat_stride", 0),
        ("max_switch_search", 0),
        ("allow_retreat", 3),
        ("allow_retreat", -1),
        ("retreat_probes", -1),
        ("retreat_tol", 0),
        ("retreat_tol", "nan"),
        ("policy", 1),
        ("dt", 1e-300),
        ("dt", 64 * 2.0**-52 * 0.99),
        ("dt", -1e-3),
        ("dt", 0),
        ("sdd_margin", -1e-12),
        ("sdd_margin", "nan"),
        ("sdd_margin", "inf"),
        ("sdd_margin", "-inf"),
        ("sdd_margin_frac", -1e-12),
        ("sdd_margin_frac", 0.5),
        ("sdd_margin_frac", 1.0),
        ("sdd_margin_frac", "nan"),
        ("sdd_margin_frac", "inf"),
    ],
)
def test_inconsistent_settings_are_refused_up_front(drv, field, value):
    """CC_BAD_ARG (CC_NONFINITE for NaN or inf) before any bounds call.  dt and mvc_ds must exceed 64 units
    in the last place of max(1, |s_min|, |s_max|) (4 times that for mvc_ds,
    whose central difference takes a quarter of it): below, a step at unit
    speed cannot move s.  cc_config_default refuses such a dt too."""
    st0, st, calls = map(int, run(drv, "cfg", field, value).split())
    # a non-finite setting is CC_NONFINITE, wherever it is (issue 21), an out-of-range one BAD_ARG
    want = "NONFINITE" if isinstance(value, str) else "BAD_ARG"
    assert st == CC_STATUS[want] and calls == 0, (field, value, st, calls)
    if field == "dt":
        assert st0 == CC_STATUS["BAD_ARG"], st0


def test_config_default_refuses_a_domain_too_narrow_for_its_scan(drv):
    """At |s| = 1e9 a domain 1e-3 wide has an MVC scan step (width / 2000)
    below the rounding of s: CC_BAD_ARG; a domain 1e3 wide is fine there."""
    assert int(run(drv, "cfg", "domain", 1e-3).split()[0]) == CC_STATUS["BAD_ARG"]
    assert int(run(drv, "cfg", "domain", 1e3).split()[0]) == 0


# ------------------------------------------------------ buffer sizes (issue 10)
@pytest.mark.parametrize(
    "case,mode",
    [(0, 0), (0, 1), (1, 0), (1, 1)],
    ids=["fig3-paper", "fig3-consistent", "fig4-paper", "fig4-consistent"],
)
def test_plan_size_suffices_and_one_less_is_max_steps(drv, case, mode):
    """cc_plan_size's capacities give the plan of the full buffers (same
    duration, switches and knot count), in buffers of exactly that size (on
    the heap, so that ASan sees a write past them); one knot less of either
    gives CC_MAX_STEPS."""
    full, _ = plan(drv, case, mode, 1e-3)
    assert full["st"] == 0
    st, tn, wn = map(int, run(drv, "size", case, mode, 1e-3).split())
    assert st == 0 and tn >= full["n"] and wn > 0, (st, tn, wn)
    got, _ = plan(drv, case, mode, 1e-3, tcap=tn, wcap=wn)
    assert got["st"] == 0 and got["duration"] == full["duration"] and got["sw"] == full["sw"] and got["n"] == full["n"]
    for tcap, wcap in ((tn - 1, wn), (tn, wn - 1)):
        r, _ = plan(drv, case, mode, 1e-3, tcap=tcap, wcap=wcap)
        assert r["st"] == CC_STATUS["MAX_STEPS"], (tcap, wcap, r)


FW_SIZE = r"""
#include <stdio.h>
#include "cc_phase.h"
#include "paper_pr_f32.h"
static cc_knot traj[20000], work[40000];
int main(void)
{
    paper_pr_f32_params p; paper_pr_f32_cc_ctx ctx; float a[2], b[2], s0, s1; cc_config cfg; cc_problem pb;
    int tn = 0, wn = 0, st = paper_pr_f32_case(0, &p, a, b);
    if (st == 0) st = paper_pr_f32_range(&p, &s0, &s1);
    if (st == 0) st = cc_config_default(&cfg, s0, s1, 1e-3f);
    ctx.p = &p; ctx.mode = PAPER_PR_F32_MODE_PAPER;
    pb.cfg = &cfg; pb.bf = paper_pr_f32_cc_bounds; pb.ctx = &ctx;
    pb.s_start = a[0]; pb.sd_start = a[1]; pb.s_goal = b[0]; pb.sd_goal = b[1];
    if (st == 0) st = cc_plan_size(&pb, traj, 20000, work, 40000, &tn, &wn);
    printf("%d %d %d\n", st, tn, wn);
    return 0;
}
"""


def test_firmware_example_buffers_hold_the_dry_runs_sizes_with_a_margin(tmp_path):
    """embedded/fw_example.c sizes its static buffers from a dry run on the
    host with the float runtime (its plan: case 0, paper mode, dt = 1 ms):
    FW_KNOTS and FW_WORK must be at least 1.25 times what cc_plan_size
    reports (the margin covers the target's libm and other parameters)."""
    import re

    f32 = os.path.join(ROOT, "generated", "paper_pr_f32")
    if not os.path.exists(os.path.join(f32, "paper_pr_f32.c")):
        pytest.skip("generated/paper_pr_f32 not present")
    (tmp_path / "fw_size.c").write_text(FW_SIZE)
    exe = tmp_path / "fw_size"
    r = subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-DCC_SINGLE",
            "-I",
            RUNTIME,
            "-I",
            f32,
            str(tmp_path / "fw_size.c"),
        ]
        + RUNTIME_SRCS
        + [os.path.join(f32, "paper_pr_f32.c"), "-lm", "-o", str(exe)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    st, tn, wn = map(int, subprocess.run([str(exe)], capture_output=True, text=True, timeout=120).stdout.split())
    assert st == 0
    src = open(os.path.join(ROOT, "embedded", "fw_example.c")).read()
    knots = int(re.search(r"#define FW_KNOTS\s+(\d+)", src).group(1))
    work = int(re.search(r"#define FW_WORK\s+(\d+)", src).group(1))
    assert knots >= 1.25 * tn and work >= 1.25 * wn, (knots, tn, work, wn)


# ------------------------------------------------------------------ item 10
@pytest.mark.slow
def test_make_fuzz_builds_every_fuzzer_from_scratch_and_runs_it(tmp_path):
    """`make fuzz` from a clean build directory (it used to stop at "No rule to
    make target build/fuzz/fuzz_paper_pr": a pattern rule replaces only the
    first % of a prerequisite), with a short run of each fuzzer."""
    if shutil.which("clang") is None:
        pytest.skip("clang not installed")
    # a copy of the sources, so that build/fuzz starts empty and nothing of the tree is touched
    src = tmp_path / "tree"
    for d in ("fuzz", "runtime", "generated", "scenes"):
        shutil.copytree(os.path.join(ROOT, d), src / d)
    shutil.copy(os.path.join(ROOT, "Makefile"), src / "Makefile")
    r = subprocess.run(
        ["make", "-o", ".venv/.base", "fuzz", "FUZZ_RUNS=3000", "PY=true"],
        cwd=src,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    scenes = sorted(p.name for p in (src / "generated").iterdir() if (p / (p.name + ".c")).exists())
    for s in scenes + ["runtime", "runtime_f32"]:
        assert (src / "build" / "fuzz" / ("fuzz_" + s)).exists(), s
    assert r.stderr.count("Done 3000 runs") == len(scenes), r.stderr[-2000:]
    assert r.stderr.count("Done %d runs" % (3000 // 64 + 1)) == 2, r.stderr[-2000:]
