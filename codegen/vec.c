/*
 * vec.c - array loops over a generated scene's functions, for the Python API
 * (codegen/api/api.py): one C call per array instead of one per point.
 *
 * Compiled once per scene with the scene's header forced in and its prefix
 * given on the command line, e.g.
 *   cc -std=c99 -include paper_pr.h -DCG_P=paper_pr -DCG_PU=PAPER_PR -DCG_REAL=double ...
 * Each function evaluates point i into row i of the outputs (row-major, the
 * scene's sizes per row) and writes point i's status into status[i]; rows of
 * points that did not return OK are NaN. Returns 0, or 6 (BAD_ARG) for a NULL
 * pointer or n < 0. C99, no heap, no globals.
 */
#include <math.h>
#include <stddef.h>

#define CG_CAT(a, b) a##b
#define CG_X(a, b) CG_CAT(a, b)
#define CG_FN(name) CG_X(CG_P, name)       /* CG_FN(_bounds) -> paper_pr_bounds */
#define CG_SZ(name) CG_X(CG_PU, name)      /* CG_SZ(_NQ) -> PAPER_PR_NQ          */
#define CG_T(name) CG_X(CG_P, name)        /* CG_T(_params) -> paper_pr_params  */

typedef CG_REAL cg_real;

static void cg_fill_nan(cg_real *row, int n)
{
    int j;
    for (j = 0; j < n; ++j) row[j] = (cg_real)NAN;
}

int CG_FN(_vec_bounds)(const CG_T(_params) *p, int mode, long n, const cg_real *s, const cg_real *sd,
                       int *status, int *n_out, cg_real *lo, cg_real *hi)
{
    long i;
    if (!p || !s || !sd || !status || !n_out || !lo || !hi || n < 0) return 6;
    for (i = 0; i < n; ++i) {
        CG_T(_interval) iv[CG_SZ(_MAX_INTERVALS)];
        int k = 0, j;
        const int st = CG_FN(_bounds)(p, mode, s[i], sd[i], iv, &k);
        status[i] = st;
        if (st != 0 || k < 0 || k > CG_SZ(_MAX_INTERVALS)) k = 0;
        n_out[i] = k;
        for (j = 0; j < CG_SZ(_MAX_INTERVALS); ++j) {
            lo[i * CG_SZ(_MAX_INTERVALS) + j] = j < k ? iv[j].lo : (cg_real)NAN;
            hi[i * CG_SZ(_MAX_INTERVALS) + j] = j < k ? iv[j].hi : (cg_real)NAN;
        }
    }
    return 0;
}

int CG_FN(_vec_path)(const CG_T(_params) *p, long n, const cg_real *s, int *status,
                     cg_real *q, cg_real *dq, cg_real *ddq)
{
    long i;
    const int m = CG_SZ(_NQ);
    if (!p || !s || !status || !q || !dq || !ddq || n < 0) return 6;
    for (i = 0; i < n; ++i) {
        const int st = CG_FN(_path)(p, s[i], q + i * m, dq + i * m, ddq + i * m);
        status[i] = st;
        if (st != 0) {
            cg_fill_nan(q + i * m, m);
            cg_fill_nan(dq + i * m, m);
            cg_fill_nan(ddq + i * m, m);
        }
    }
    return 0;
}

int CG_FN(_vec_phase)(const CG_T(_params) *p, long n, const cg_real *s, int *status,
                      cg_real *u1, cg_real *u2, cg_real *u3)
{
    long i;
    const int m = CG_SZ(_NC);
    if (!p || !s || !status || !u1 || !u2 || !u3 || n < 0) return 6;
    for (i = 0; i < n; ++i) {
        const int st = CG_FN(_phase)(p, s[i], u1 + i * m, u2 + i * m, u3 + i * m);
        status[i] = st;
        if (st != 0) {
            cg_fill_nan(u1 + i * m, m);
            cg_fill_nan(u2 + i * m, m);
            cg_fill_nan(u3 + i * m, m);
        }
    }
    return 0;
}

int CG_FN(_vec_controls)(const CG_T(_params) *p, long n, const cg_real *s, const cg_real *sd,
                         const cg_real *sdd, int *status, cg_real *qr, cg_real *dqr, cg_real *ddqr)
{
    long i;
    const int m = CG_SZ(_NQ_R);
    if (!p || !s || !sd || !sdd || !status || !qr || !dqr || !ddqr || n < 0) return 6;
    for (i = 0; i < n; ++i) {
        const int st = CG_FN(_controls)(p, s[i], sd[i], sdd[i], qr + i * m, dqr + i * m, ddqr + i * m);
        status[i] = st;
        if (st != 0) {
            cg_fill_nan(qr + i * m, m);
            cg_fill_nan(dqr + i * m, m);
            cg_fill_nan(ddqr + i * m, m);
        }
    }
    return 0;
}
