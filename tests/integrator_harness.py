"""Build and load runtime/cc_phase.c (plus toy bounds and, when present, the
generated paper_pr scene with a 5-line adaptor) as a shared library via cffi.

The C sources of the toy bounds and of the adaptor live here as strings so
that the only C files in the tree are the runtime's.  Compiling (cached by
the sources' contents), declaring from the headers and opening are
contactgen's API (codegen/api/api.py), as for tests/cload.py: one loader.
"""

import glob
import hashlib
import os

from contactgen.api import api
from contactgen import resources

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNTIME = os.path.join(ROOT, "runtime")
# every runtime/cc_*.c is linked, so that a new runtime file needs no edit here
RUNTIME_SRCS = sorted(glob.glob(os.path.join(RUNTIME, "cc_*.c")))
RUNTIME_HDRS = sorted(glob.glob(os.path.join(RUNTIME, "cc_*.h")))
PAPER_DIR = os.path.join(ROOT, "generated", "paper_pr")

TOY_C = r"""
#include <math.h>
#include "cc_phase.h"

/* kind 0 "pendulum": s_ddot in [-a(s) + b sd^2, a(s) - c sd^2] with
 *   a(s) = a0 + a1 sin(k s), clipped to [-Theta, Theta]; empty above the
 *   max-velocity curve sd^2 = 2 a / (b + c).
 * kind 1 "retreat": s_ddot in [-A, min(A, c1 (s1 - s) + c2 sd^2)]: at rest
 *   right of s1 only backward accelerations are admissible.  With
 *   static_eq != 0 the point {0} is added at rest (static equilibrium).
 * kind 2: the constant interval [a0, a1].
 * kind 3: [-A, a0] for s < s1 and [-A, a1] for s >= s1 (a jump of the bound).
 * kind 4: [-A, a0] for s < s1, [-A, a1] for s1 <= s < k, [-A, b] for s >= k
 *   (two jumps, as close as one likes).
 */
typedef struct {
    int kind;
    double a0, a1, k, b, c, Theta;
    double A, c1, s1, c2;
    int static_eq;
    double s_min, s_max;
    int calls;  /* unused by C (ctx is const); kept for layout */
} toy_params;

int toy_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const toy_params *p = (const toy_params *)ctx;
    double lo, hi;
    if (!p || !n) return 6;
    *n = 0;
    if (!isfinite(s) || !isfinite(sd)) return 3;
    if (s < p->s_min || s > p->s_max) return 2;
    if (p->kind == 0) {
        double a = p->a0 + p->a1 * sin(p->k * s);
        lo = -a + p->b * sd * sd;
        hi = a - p->c * sd * sd;
        if (lo < -p->Theta) lo = -p->Theta;
        if (hi > p->Theta) hi = p->Theta;
        if (lo > hi) return 1;
        lohi[0][0] = lo; lohi[0][1] = hi; *n = 1;
        return 0;
    }
    if (p->kind == 1) {
        lo = -p->A;
        hi = p->c1 * (p->s1 - s) + p->c2 * sd * sd;
        if (hi > p->A) hi = p->A;
        if (lo > hi) return 1;
        lohi[0][0] = lo; lohi[0][1] = hi; *n = 1;
        if (p->static_eq && sd == 0.0 && hi < 0.0) {
            lohi[1][0] = 0.0; lohi[1][1] = 0.0; *n = 2;
        }
        return 0;
    }
    if (p->kind == 3) {            /* a jump in s: [-A, a0] for s < s1, [-A, a1] beyond */
        hi = (s < p->s1) ? p->a0 : p->a1;
        lohi[0][0] = -p->A; lohi[0][1] = hi; *n = 1;
        return 0;
    }
    if (p->kind == 4) {            /* two jumps in s: [-A, a0], [-A, a1] from s1, [-A, b] from k */
        hi = (s < p->s1) ? p->a0 : (s < p->k) ? p->a1 : p->b;
        lohi[0][0] = -p->A; lohi[0][1] = hi; *n = 1;
        return 0;
    }
    if (p->kind == 2) {            /* constant [a0, a1] */
        if (p->a0 > p->a1) return 1;
        lohi[0][0] = p->a0; lohi[0][1] = p->a1; *n = 1;
        return 0;
    }
    return 6;
}

/* a fake 1-joint "robot": q = s, dq = sd, ddq = sdd */
int toy_controls(const void *ctx, double s, double sd, double sdd, int nq_r,
                 double *qr, double *dqr, double *ddqr)
{
    (void)ctx;
    if (nq_r != 1) return 6;
    qr[0] = s; dqr[0] = sd; ddqr[0] = sdd;
    return 0;
}

/* a callback that returns garbage, for the error tests */
int bad_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    (void)ctx; (void)s; (void)sd;
    lohi[0][0] = 1.0; lohi[0][1] = 0.0; *n = 1;
    return 0;
}
int nan_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    (void)ctx; (void)s; (void)sd;
    lohi[0][0] = -1.0; lohi[0][1] = NAN; *n = 1;
    return 0;
}

/* another callback's set shrunk by a safety margin, as the callback's author
 * would do it (the reference for cc_config.sdd_margin / sdd_margin_frac):
 * [lo, hi] -> [lo + m, hi - m], m = margin + frac (hi - lo) (the width
 * spelled frac hi - frac lo, as documented in the runtime, so that the two
 * agree bitwise); an interval with lo + m > hi - m is dropped, none left:
 * INFEASIBLE (1) */
typedef struct {
    int (*inner)(const void *ctx, double s, double sd, double lohi[][2], int *n);
    const void *ictx;
    double margin, frac;
} margin_ctx;

int margin_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const margin_ctx *c = (const margin_ctx *)ctx;
    double in[3][2];
    int i, k = 0, m = 0, st = c->inner(c->ictx, s, sd, in, &m);
    *n = 0;
    if (st != 0) return st;
    for (i = 0; i < m && i < 3; ++i) {
        double w = c->margin + (c->frac * in[i][1] - c->frac * in[i][0]);
        double lo = in[i][0] + w, hi = in[i][1] - w;
        if (lo <= hi) { lohi[k][0] = lo; lohi[k][1] = hi; ++k; }
    }
    *n = k;
    return k > 0 ? 0 : 1;
}
"""

ADAPTOR_C = r"""
#include "paper_pr.h"
#include "cc_phase.h"

typedef struct { const paper_pr_params *p; int mode; } pp_ctx;

int pp_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const pp_ctx *c = (const pp_ctx *)ctx;
    paper_pr_interval iv[PAPER_PR_MAX_INTERVALS]; int i, st;
    st = paper_pr_bounds(c->p, c->mode, s, sd, iv, n);
    for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = iv[i].lo; lohi[i][1] = iv[i].hi; }
    return st;
}

int pp_controls(const void *ctx, double s, double sd, double sdd, int nq_r,
                double *qr, double *dqr, double *ddqr)
{
    const pp_ctx *c = (const pp_ctx *)ctx;
    if (nq_r != PAPER_PR_NQ_R) return 6;
    return paper_pr_controls(c->p, s, sd, sdd, qr, dqr, ddqr);
}
"""

# The runtime's declarations come from its header (preprocessed, as
# tests/cload.py does for the generated ones), so that a changed struct can
# never be read with a stale layout; the toy callbacks are declared here.
CDEF_TOY = r"""
typedef struct {
    int kind; double a0, a1, k, b, c, Theta; double A, c1, s1, c2;
    int static_eq; double s_min, s_max; int calls;
} toy_params;
int toy_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
int toy_controls(const void *ctx, double s, double sd, double sdd, int nq_r, double *qr, double *dqr, double *ddqr);
int bad_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
int nan_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
typedef struct {
    int (*inner)(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
    const void *ictx;
    double margin, frac;
} margin_ctx;
int margin_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
"""

CC_STATUS = dict(
    OK=0,
    INFEASIBLE=1,
    DOMAIN=2,
    NONFINITE=3,
    SINGULAR=4,
    BAD_PARAM=5,
    BAD_ARG=6,
    CONTACT=7,
    MAX_STEPS=8,
    STUCK=9,
    NO_SWITCH=10,
    CB_ERROR=11,
    NO_RETREAT=12,
    COARSE_DT=13,
    TWO_REVERSALS=14,
    START_INFEASIBLE=15,
    GOAL_INFEASIBLE=16,
    BUDGET=17,
)
POLICY_MAX, POLICY_MIN, POLICY_FIXED = 0, 1, 2
SW_ACC_TO_DEC, SW_MVC_TOUCH, SW_MVC_POINT, SW_RETREAT_BRAKE, SW_REST = 1, 2, 3, 4, 5


def paper_available():
    return os.path.exists(os.path.join(PAPER_DIR, "paper_pr.h")) and os.path.exists(
        os.path.join(PAPER_DIR, "paper_pr.c")
    )


def _paper_sizes():
    hdr = open(os.path.join(PAPER_DIR, "paper_pr.h")).read()
    m = api.int_macros(hdr)
    return {k: m["PAPER_PR_" + k] for k in ("NQ", "NQ_R", "NC", "FA_MAX_ROWS")}


CDEF_ADAPTOR = """
typedef struct { const paper_pr_params *p; int mode; } pp_ctx;
int pp_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
int pp_controls(const void *ctx, double s, double sd, double sdd, int nq_r, double *qr, double *dqr, double *ddqr);
"""


def _build_dir():
    from cload import BUILD

    return BUILD / "harness"


class Lib:
    def __init__(self, with_paper=None):
        if with_paper is None:
            with_paper = paper_available()
        self.with_paper = with_paper
        self.sizes = {}
        bdir = _build_dir()
        bdir.mkdir(parents=True, exist_ok=True)
        strings = [("toy.c", TOY_C)] + ([("adaptor.c", ADAPTOR_C)] if with_paper else [])
        cfiles = []
        for name, text in strings:  # content-named, so concurrent runs never see a partial file
            f = bdir / f"{name[:-2]}-{hashlib.sha1(text.encode()).hexdigest()[:12]}.c"
            if not f.exists():
                tmp = f.with_suffix(f".{os.getpid()}.tmp")
                tmp.write_text(text)
                os.replace(tmp, f)
            cfiles.append(f)
        cfiles += resources.runtime_sources()
        incs, headers = [RUNTIME], list(resources.runtime_headers())
        if with_paper:
            cfiles.append(os.path.join(PAPER_DIR, "paper_pr.c"))
            incs.append(PAPER_DIR)
            headers.append(os.path.join(PAPER_DIR, "paper_pr.h"))
            self.sizes = _paper_sizes()
        so = api.compile_shared(cfiles, incs, out_dir=bdir, stem="ccphase")
        cdef = api.header_cdef(headers) + CDEF_TOY + (CDEF_ADAPTOR if with_paper else "")
        L = api.Library(so, cdef)
        self.ffi, self.lib = L.ffi, L.lib

    # ---------------------------------------------------------------- helpers
    def config(self, s_min, s_max, dt, **kw):
        cfg = self.ffi.new("cc_config *")
        st = self.lib.cc_config_default(cfg, s_min, s_max, dt)
        assert st == 0, st
        for k, v in kw.items():
            setattr(cfg, k, v)
        return cfg

    def toy(self, kind=0, **kw):
        p = self.ffi.new("toy_params *")
        defaults = dict(
            kind=kind,
            a0=1.0,
            a1=0.5,
            k=3.0,
            b=0.5,
            c=1.0,
            Theta=1e9,
            A=10.0,
            c1=10.0,
            s1=0.0,
            c2=5.0,
            static_eq=0,
            s_min=-2.0,
            s_max=3.0,
        )
        defaults.update(kw)
        for k, v in defaults.items():
            setattr(p, k, v)
        return p

    def knots_to_arrays(self, kn, n):
        import numpy as np

        a = np.array([[kn[i].t, kn[i].s, kn[i].sd, kn[i].sdd] for i in range(n)])
        return a.reshape(-1, 4)

    def integrate(self, cfg, bf, ctx, dir, policy, s0, sd0, t_end, stop_at_rest=1, sdd_fixed=0.0, cap=200000):
        kn = self.ffi.new("cc_knot[]", cap)
        n = self.ffi.new("int *")
        res = self.ffi.new("cc_result *")
        st = self.lib.cc_integrate(cfg, bf, ctx, dir, policy, sdd_fixed, s0, sd0, t_end, stop_at_rest, kn, cap, n, res)
        return st, self.knots_to_arrays(kn, n[0]), res

    def plan(self, cfg, bf, ctx, s0, sd0, sg, sdg, cap=200000, wcap=400000):
        traj = self.ffi.new("cc_knot[]", cap)
        work = self.ffi.new("cc_knot[]", wcap)
        res = self.ffi.new("cc_result *")
        st = self.lib.cc_plan(cfg, bf, ctx, s0, sd0, sg, sdg, traj, cap, work, wcap, res)
        arr = self.knots_to_arrays(traj, res.n_knots) if st == 0 else None
        return st, arr, res, traj

    def resample(self, traj, n, period, cf=None, cctx=None, nq_r=1, cap=200000):
        import numpy as np

        ffi = self.ffi
        smp = ffi.new("cc_knot[]", cap)
        qr = ffi.new("double[]", cap * nq_r)
        dqr = ffi.new("double[]", cap * nq_r)
        ddqr = ffi.new("double[]", cap * nq_r)
        ns = ffi.new("int *")
        st = self.lib.cc_resample(
            traj,
            n,
            period,
            cf if cf is not None else ffi.NULL,
            cctx if cctx is not None else ffi.NULL,
            nq_r,
            smp,
            qr,
            dqr,
            ddqr,
            cap,
            ns,
        )
        if st != 0:
            return st, None, None
        m = ns[0]
        S = self.knots_to_arrays(smp, m)
        Q = None
        if cf is not None:
            Q = np.array([[qr[i], dqr[i], ddqr[i]] for i in range(m * nq_r)]).reshape(m, nq_r, 3)
        return st, S, Q

    def switches(self, res):
        return [(res.sw[i].kind, res.sw[i].t, res.sw[i].s, res.sw[i].sd) for i in range(res.n_switch)]

    # ----------------------------------------------------------------- paper
    def paper_case(self, i, mode):
        ffi = self.ffi
        p = ffi.new("paper_pr_params *")
        start = ffi.new("double[2]")
        goal = ffi.new("double[2]")
        st = self.lib.paper_pr_case(i, p, start, goal)
        assert st == 0, st
        smin = ffi.new("double *")
        smax = ffi.new("double *")
        st = self.lib.paper_pr_range(p, smin, smax)
        assert st == 0, st
        ctx = ffi.new("pp_ctx *")
        ctx.p = p
        ctx.mode = mode
        return dict(p=p, ctx=ctx, start=(start[0], start[1]), goal=(goal[0], goal[1]), s_min=smin[0], s_max=smax[0])

    def paper_bounds(self, case, s, sd):
        ffi = self.ffi
        out = ffi.new("paper_pr_interval[3]")
        n = ffi.new("int *")
        st = self.lib.paper_pr_bounds(case["p"], case["ctx"].mode, s, sd, out, n)
        return st, [(out[i].lo, out[i].hi) for i in range(n[0])]

    def toy_bounds(self, ctx, s, sd):
        lohi = self.ffi.new("double[3][2]")
        n = self.ffi.new("int *")
        st = self.lib.toy_bounds(ctx, s, sd, lohi, n)
        return st, [(lohi[i][0], lohi[i][1]) for i in range(n[0])]


_LIB = None


def get_lib():
    global _LIB
    if _LIB is None:
        _LIB = Lib()
    return _LIB


# ------------------------------------------------------------------ toppra
def toppra_rows(L, case, direction=1):
    """rows(s) -> (n_rows, 3): the constraint rows of the generated bounds,
    F_A (u1 s'' + u2 s_dot^2 + u3) <= 0 from NAME_phase and NAME_cone, as
    [F_A u1, F_A u2, F_A u3] padded to FA_MAX_ROWS; and FA_MAX_ROWS."""
    import numpy as np

    ffi, lib = L.ffi, L.lib
    NC, NFA = L.sizes["NC"], L.sizes["FA_MAX_ROWS"]
    u1, u2, u3 = (ffi.new("double[%d]" % NC) for _ in range(3))
    F = ffi.new("double[%d][%d]" % (NFA, NC))
    nr, ne = ffi.new("int *"), ffi.new("int *")

    def rows(s):
        assert lib.paper_pr_phase(case["p"], s, u1, u2, u3) == 0
        assert lib.paper_pr_cone(case["p"], s, direction, F, nr, ne) == 0
        FA = np.frombuffer(ffi.buffer(F), dtype=np.float64).reshape(NFA, NC)[: nr[0]]
        U = np.array([[u1[j], u2[j], u3[j]] for j in range(NC)])
        R = np.zeros((NFA, 3))
        R[: nr[0]] = FA @ U
        return R

    return rows, NFA


def toppra_run(rows, NFA, Theta, s0, s1, n_grid, pre=True):
    """Time-optimal duration rest-to-rest on [s0, s1] by toppra (seidel) with
    the rows as a linear constraint and |s''| <= Theta.  pre: evaluate the rows
    before the timed region (times toppra's solver only).  Returns
    (duration or None, seconds spent in toppra)."""
    import time
    import numpy as np
    import toppra
    import toppra.algorithm as ta
    import toppra.constraint as tc

    grid = np.linspace(s0, s1, n_grid)

    class PhaseConstraint(tc.LinearConstraint):
        def __init__(self, R):
            super().__init__()
            self.identical = True
            self.n_extra_vars = 0
            self.R = R

        def compute_constraint_params(self, path, gridpoints, *a, **k):
            R = self.R if self.R is not None else np.array([rows(s) for s in gridpoints])
            N1 = len(gridpoints)
            # tiny slack: the equality rows come as +/- pairs (F_A g <= 0)
            return (
                R[:, :, 0],
                R[:, :, 1],
                R[:, :, 2],
                np.eye(NFA),
                1e-9 * np.ones(NFA),
                np.tile([-Theta, Theta], (N1, 1)),
                None,
            )

    R = np.array([rows(s) for s in grid]) if pre else None
    path = toppra.SplineInterpolator([s0, s1], [[s0], [s1]])
    t0 = time.perf_counter()
    alg = ta.TOPPRA([PhaseConstraint(R)], path, gridpoints=grid, solver_wrapper="seidel")
    sdd, sd, v, K = alg.compute_parameterization(0, 0, return_data=True)
    el = time.perf_counter() - t0
    if sd is None:
        return None, el
    sdv = np.asarray(sd)
    return float(np.sum(2 * np.diff(grid) / (sdv[1:] + sdv[:-1]))), el


def toppra_duration(L, case, s0, s1, n_grid=801, direction=1):
    """toppra's time-optimal duration on the generated constraint (rows
    evaluated inside toppra's call).  Returns (duration, seconds)."""
    rows, NFA = toppra_rows(L, case, direction)
    return toppra_run(rows, NFA, case["p"].Theta, s0, s1, n_grid, pre=False)
