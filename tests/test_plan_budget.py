"""cc_config.max_calls (issue 23): a cap on the bounds calls of one cc_plan / cc_replan, which
ends the search with CC_BUDGET ("bounds-call budget exhausted") and never a wrong OK. A C
driver counts the calls itself (a wrapping callback: the reference, independent of the
runtime's own count res.n_calls), on fig4 (paper_pr case 1), both modes:

- max_calls 0 (cc_config_default's) is the plan without a cap, bit for bit;
- max_calls = N, the calls the uncapped plan made, gives that same plan bit for bit (the cap
  is not reached), and max_calls = N - 1 gives CC_BUDGET after exactly N - 1 calls;
- a tiny cap (50) gives CC_BUDGET promptly: at most 50 calls, no knots;
- the same for cc_replan from a perturbed state of that plan;
- through the Python API: Scene.plan(..., max_calls=...) is a StatusError naming BUDGET.
"""

import os
import shutil
import subprocess
import warnings

import pytest

import contactgen
from contactgen.api.native import STATUS_NAMES, StatusError
from integrator_harness import PAPER_DIR, ROOT, RUNTIME, RUNTIME_SRCS, paper_available

pytestmark = pytest.mark.skipif(not paper_available(), reason="generated/paper_pr not present")

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cc_phase.h"
#include "paper_pr.h"

typedef struct { const paper_pr_cc_ctx *inner; long calls; } count_ctx;
static int counted(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    count_ctx *c = (count_ctx *)ctx;   /* the driver's own counter (not const: a test driver) */
    ++c->calls;
    return paper_pr_cc_bounds(c->inner, s, sd, lohi, n);
}

/* FNV-1a over the knots' bytes: the plan bit for bit */
static unsigned long long digest(const cc_knot *k, int n)
{
    const unsigned char *b = (const unsigned char *)k;
    unsigned long long h = 1469598103934665603ULL;
    size_t i;
    for (i = 0; i < sizeof(cc_knot) * (size_t)(n > 0 ? n : 0); ++i) h = (h ^ b[i]) * 1099511628211ULL;
    return h;
}

static void out(int st, long calls, const cc_result *r, const cc_knot *k)
{
    printf("%d %ld %d %d %a %016llx\n", st, calls, r->n_calls, r->n_knots, (double)r->duration,
           st == CC_OK ? digest(k, r->n_knots) : 0ULL);
}

enum { TCAP = 20000, WCAP = 80000 };

int main(int argc, char **argv)
{
    paper_pr_params p;
    paper_pr_cc_ctx in;
    count_ctx cc;
    cc_config cfg;
    cc_result res, r1;
    double a[2], b[2], s0, s1;
    cc_knot *traj = malloc(sizeof(cc_knot) * TCAP), *work = malloc(sizeof(cc_knot) * WCAP);
    cc_knot *prev = malloc(sizeof(cc_knot) * TCAP);
    int st, mode, cap, n1, i;
    if (argc != 4 || !traj || !work || !prev) return 2;
    mode = atoi(argv[2]); cap = atoi(argv[3]);
    if (paper_pr_case(1, &p, a, b) != 0 || paper_pr_range(&p, &s0, &s1) != 0) return 3;
    in.p = &p; in.mode = mode; cc.inner = &in; cc.calls = 0;
    if (cc_config_default(&cfg, s0, s1, 1e-3) != CC_OK) return 3;
    if (!strcmp(argv[1], "plan")) {
        cfg.max_calls = cap;
        st = cc_plan(&cfg, counted, &cc, a[0], a[1], b[0], b[1], traj, TCAP, work, WCAP, &res);
        out(st, cc.calls, &res, traj);
        return 0;
    }
    if (!strcmp(argv[1], "replan")) {     /* from a state a quarter along the uncapped plan, moved */
        st = cc_plan(&cfg, counted, &cc, a[0], a[1], b[0], b[1], prev, TCAP, work, WCAP, &r1);
        if (st != CC_OK) return 4;
        n1 = r1.n_knots;
        i = n1 / 4;
        cfg.max_calls = cap; cc.calls = 0;
        st = cc_replan(&cfg, counted, &cc, prev, n1, &r1, prev[i].s + 0.01, prev[i].sd * 1.03, b[0], b[1],
                       traj, TCAP, work, WCAP, &res);
        out(st, cc.calls, &res, traj);
        return 0;
    }
    return 2;
}
"""


@pytest.fixture(scope="module")
def drv(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    d = tmp_path_factory.mktemp("budget")
    (d / "drv.c").write_text(DRIVER)
    exe = d / "drv"
    cmd = [cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-I", RUNTIME, "-I", PAPER_DIR]
    cmd += [str(d / "drv.c")] + RUNTIME_SRCS + [os.path.join(PAPER_DIR, "paper_pr.c"), "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return exe


def run(exe, what, mode, cap):
    r = subprocess.run([str(exe), what, str(mode), str(cap)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (what, mode, cap, r.returncode, r.stderr[-2000:])
    st, calls, n_calls, n_knots, dur, dig = r.stdout.split()
    return dict(st=int(st), calls=int(calls), n_calls=int(n_calls), n=int(n_knots), dur=dur, dig=dig)


BUDGET = next(k for k, v in STATUS_NAMES.items() if v == "BUDGET")


@pytest.mark.parametrize("what", ["plan", "replan"])
@pytest.mark.parametrize("mode", [0, 1])
def test_a_cap_ends_the_search_with_budget_and_never_changes_a_plan(drv, what, mode):
    free = run(drv, what, mode, 0)
    assert free["st"] == 0 and free["n"] > 0, free
    assert free["n_calls"] == free["calls"] > 50  # the runtime's count is the driver's
    n = free["calls"]
    assert run(drv, what, mode, n) == free  # the cap not reached: the same plan, bit for bit
    short = run(drv, what, mode, n - 1)
    assert (short["st"], short["calls"], short["n_calls"], short["n"]) == (BUDGET, n - 1, n - 1, 0), short
    tiny = run(drv, what, mode, 50)
    assert tiny["st"] == BUDGET and tiny["calls"] <= 50 and tiny["n"] == 0, tiny


def test_budget_through_the_python_api():
    sc = contactgen.load(os.path.join(ROOT, "generated", "paper_pr"))
    c = sc.case(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", contactgen.PaperModeWarning)
        full = sc.plan(c.start, c.goal, params=c.params, mode="paper")
        again = sc.plan(c.start, c.goal, params=c.params, mode="paper", max_calls=0)
        assert (again.duration, again.n_knots) == (full.duration, full.n_knots)
        with pytest.raises(StatusError, match=r"cc_plan returned BUDGET \(17\)") as e:
            sc.plan(c.start, c.goal, params=c.params, mode="paper", max_calls=200)
        assert "\n" not in str(e.value)
        r = sc.plan(c.start, c.goal, params=c.params, mode="paper", max_calls=200, check=False)
        assert not r.ok and r.status_name == "BUDGET" and r.n_knots == 0
        with pytest.raises(StatusError, match=r"cc_plan returned BAD_ARG"):
            sc.plan(c.start, c.goal, params=c.params, mode="paper", max_calls=-1)
