/*
 * cc_ik.c - numeric inverse kinematics: see cc_ik.h.
 */
#include "cc_ik.h"

#include <math.h>

#ifdef CC_CONE_SINGLE
#define ik_max ik_max_f32
#define ik_lin ik_lin_f32
#define ik_sign ik_sign_f32
#define ik_newton ik_newton_f32
#define ik_apply ik_apply_f32
#define ik_continue ik_continue_f32
#endif

/* max |v_i| (NaN for a NaN entry) */
static cc_real ik_max(const cc_real *v, int n)
{
    cc_real m = CC_R(0.0);
    int i;
    for (i = 0; i < n; ++i) {
        m = isnan(v[i]) || CC_FABS(v[i]) > m ? CC_FABS(v[i]) : m;
    }
    return m;
}

/* y = A^-1 b (A, b overwritten): elimination with partial pivoting; returns min |pivot| / max |pivot|
 * (0 for a zero pivot: y not written) */
static cc_real ik_lin(int n, cc_real (*A)[CC_IK_MAX], cc_real *b, cc_real *y)
{
    cc_real lo = CC_R(0.0), hi = CC_R(0.0);
    int i, j, k;
    for (k = 0; k < n; ++k) {
        int r = k;
        for (i = k + 1; i < n; ++i) {
            r = CC_FABS(A[i][k]) > CC_FABS(A[r][k]) ? i : r;
        }
        for (j = 0; j < n; ++j) {
            const cc_real t = A[k][j];
            A[k][j] = A[r][j];
            A[r][j] = t;
        }
        {
            const cc_real t = b[k];
            b[k] = b[r];
            b[r] = t;
        }
        if (!(CC_FABS(A[k][k]) > CC_R(0.0))) {
            return CC_R(0.0);
        }
        lo = k == 0 || CC_FABS(A[k][k]) < lo ? CC_FABS(A[k][k]) : lo;
        hi = CC_FABS(A[k][k]) > hi ? CC_FABS(A[k][k]) : hi;
        for (i = k + 1; i < n; ++i) {
            const cc_real f = A[i][k] / A[k][k];
            for (j = k; j < n; ++j) {
                A[i][j] -= f * A[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    for (k = n - 1; k >= 0; --k) {
        cc_real t = b[k];
        for (j = k + 1; j < n; ++j) {
            t -= A[k][j] * y[j];
        }
        y[k] = t / A[k][k];
    }
    return lo / hi;
}

/* The sign of det J (elimination with partial pivoting on a copy; 0: singular) */
static cc_real ik_sign(int n, cc_real (*J)[CC_IK_MAX])
{
    cc_real A[CC_IK_MAX][CC_IK_MAX], sign = CC_R(1.0);
    int i, j, k;
    for (i = 0; i < n; ++i) {
        for (j = 0; j < n; ++j) {
            A[i][j] = J[i][j];
        }
    }
    for (k = 0; k < n; ++k) {
        int r = k;
        for (i = k + 1; i < n; ++i) {
            r = CC_FABS(A[i][k]) > CC_FABS(A[r][k]) ? i : r;
        }
        if (r != k) {
            sign = -sign;
            for (j = 0; j < n; ++j) {
                const cc_real t = A[k][j];
                A[k][j] = A[r][j];
                A[r][j] = t;
            }
        }
        if (!(CC_FABS(A[k][k]) > CC_R(0.0))) {
            return CC_R(0.0);
        }
        sign = A[k][k] < CC_R(0.0) ? -sign : sign;
        for (i = k + 1; i < n; ++i) {
            const cc_real f = A[i][k] / A[k][k];
            for (j = k; j < n; ++j) {
                A[i][j] -= f * A[k][j];
            }
        }
    }
    return sign;
}

/* x solving F(x, s) = 0 from x0: (J^T J + lam diag(J^T J)) dx = -J^T F, lam / 10 on a step that lowers
 * max |F|, lam * 10 (the step refused) else; J at x. OK, or DOMAIN (not converged) */
static int ik_newton(const cc_ik_system *a, const void *ctx, cc_real s, const cc_real *x0, cc_real *x,
    cc_real (*J)[CC_IK_MAX])
{
    cc_real F[CC_IK_MAX], F2[CC_IK_MAX], J2[CC_IK_MAX][CC_IK_MAX], A[CC_IK_MAX][CC_IK_MAX], g[CC_IK_MAX];
    cc_real dx[CC_IK_MAX], xt[CC_IK_MAX], lam = CC_R(1e-3);
    const int n = a->n;
    int i, j, k, it;
    for (i = 0; i < n; ++i) {
        x[i] = x0[i];
    }
    a->fj(ctx, s, x, F, J);
    for (it = 0; it < CC_IK_MAXIT; ++it) {
        const cc_real nf = ik_max(F, n);
        if (nf <= CC_IK_TOL_EPS * CC_EPS * (CC_R(1.0) + ik_max(x, n))) {
            return CC_IK_OK;
        }
        if (!(nf == nf) || !(ik_max(x, n) < CC_R(1e30))) {
            return CC_IK_DOMAIN;
        }
        for (i = 0; i < n; ++i) {
            g[i] = CC_R(0.0);
            for (k = 0; k < n; ++k) {
                g[i] -= J[k][i] * F[k];
            }
            for (j = 0; j < n; ++j) {
                A[i][j] = CC_R(0.0);
                for (k = 0; k < n; ++k) {
                    A[i][j] += J[k][i] * J[k][j];
                }
            }
        }
        for (i = 0; i < n; ++i) {
            A[i][i] += lam * A[i][i];
        }
        if (!(ik_lin(n, A, g, dx) > CC_R(0.0))) {
            lam *= CC_R(10.0);
            continue;
        }
        for (i = 0; i < n; ++i) {
            xt[i] = x[i] + dx[i];
        }
        a->fj(ctx, s, xt, F2, J2);
        if (ik_max(F2, n) < nf) {
            for (i = 0; i < n; ++i) {
                x[i] = xt[i];
                F[i] = F2[i];
                for (j = 0; j < n; ++j) {
                    J[i][j] = J2[i][j];
                }
            }
            lam = lam / CC_R(10.0) > CC_R(1e-12) ? lam / CC_R(10.0) : CC_R(1e-12);
        } else {
            lam *= CC_R(10.0);
        }
    }
    return CC_IK_DOMAIN;
}

/* y = J^-1 b (b overwritten, J kept); the condition estimate */
static cc_real ik_apply(int n, cc_real (*J)[CC_IK_MAX], cc_real *b, cc_real *y)
{
    cc_real A[CC_IK_MAX][CC_IK_MAX];
    int i, j;
    for (i = 0; i < n; ++i) {
        for (j = 0; j < n; ++j) {
            A[i][j] = J[i][j];
        }
    }
    return ik_lin(n, A, b, y);
}

/* The continuation's steps from x (solved at s0, J there) to s; pred: the last prediction */
static int ik_continue(const cc_ik_system *a, const void *ctx, cc_real s, cc_real s0, int steps, cc_real *x,
    cc_real (*J)[CC_IK_MAX], cc_real *pred, cc_real *d1)
{
    cc_real b[CC_IK_MAX];
    const int n = a->n;
    int i, k, st = CC_IK_OK;
    for (k = 1; st == CC_IK_OK && k <= steps; ++k) {
        const cc_real h = (s - s0) / (cc_real)steps;
        a->fs(ctx, s0 + (s - s0) * (cc_real)k / (cc_real)steps - h, x, b);
        if (!(ik_apply(n, J, b, d1) > CC_R(0.0))) {
            return CC_IK_SINGULAR;
        }
        for (i = 0; i < n; ++i) {
            pred[i] = x[i] + d1[i] * h;
        }
        st = ik_newton(a, ctx, s0 + (s - s0) * (cc_real)k / (cc_real)steps, pred, x, J);
        st = st == CC_IK_OK && ik_sign(n, J) != a->sign ? CC_IK_DOMAIN : st;
    }
    return st;
}

int cc_ik_solve(const cc_ik_system *a, const void *ctx, cc_real s, cc_real s0, cc_real span, const cc_real *seed,
    cc_real *x, cc_real *d1, cc_real *d2)
{
    cc_real J[CC_IK_MAX][CC_IK_MAX], b[CC_IK_MAX], pred[CC_IK_MAX] = { CC_R(0.0) };
    int i, n, steps = 0, st;
    if (!a || !a->fj || !a->fs || !a->r2 || !a->seed || !x || !d1 || !d2 || a->n < 1 || a->n > CC_IK_MAX) {
        return CC_IK_BAD_ARG;
    }
    n = a->n;
    st = ik_newton(a, ctx, seed ? s : s0, seed ? seed : a->seed, x, J);
    if (st == CC_IK_OK && seed) {
        for (i = 0; i < n; ++i) {
            pred[i] = seed[i];
        }
    } else if (st == CC_IK_OK && s != s0) {
        const cc_real r = (cc_real)CC_IK_STEPS * CC_FABS(s - s0) / span;
        steps = !(r < (cc_real)CC_IK_STEPS) ? CC_IK_STEPS : (int)-CC_FLOOR(-r);
    }
    st = st == CC_IK_OK ? ik_continue(a, ctx, s, s0, steps, x, J, pred, d1) : st;
    st = st == CC_IK_OK && ik_sign(n, J) != a->sign ? CC_IK_DOMAIN : st; /* another branch */
    for (i = 0; st == CC_IK_OK && (seed || steps > 0) && i < n; ++i) {
        st = CC_FABS(x[i] - pred[i]) <= CC_IK_JUMP ? CC_IK_OK : CC_IK_DOMAIN;
    }
    if (st != CC_IK_OK) {
        return st;
    }
    a->fs(ctx, s, x, b);
    if (!(ik_apply(n, J, b, d1) >= CC_IK_RCOND)) {
        return CC_IK_SINGULAR;
    }
    a->r2(ctx, s, x, d1, b);
    (void)ik_apply(n, J, b, d2);
    return CC_IK_OK;
}
