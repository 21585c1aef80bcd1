/*
 * libFuzzer harness for every public function of a generated scene.
 * Build (see fuzz/fuzz.mk):
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 *         -DSCENE=paper_pr -include generated/paper_pr/paper_pr.h fuzz/fuzz_scene.c generated/paper_pr/paper_pr.c
 *
 * The input is read as a stream of 9-byte records: a selector byte and 8 bytes of
 * payload. The selector picks a special value (NaN, +-Inf, subnormal, huge, zero,
 * the ends of the path's range, values just outside it, a default parameter value
 * scaled or negated) or the raw payload as a double. Parameters start from the
 * defaults and each field is replaced by the next record with probability 1/2.
 *
 * The properties (abort on violation; ASan and UBSan abort on memory errors and UB):
 * - every function returns a known status code (0..7), the bounds also
 *   NAME_LP_LIMIT (8) when a force cap is set (margin_fmax > 0 and finite: the
 *   LP's pivot cap, reached with absurd magnitudes, e.g. Theta 5e-324 and a
 *   cap of 1.7e308);
 * - with status OK every output is finite (never a silent NaN);
 * - bounds: OK means 1..3 disjoint sorted intervals inside [-Theta, Theta];
 *   INFEASIBLE means n_out = 0 (the clipping to [-Theta, Theta] is checked by the LP tests);
 * - cone: 0 <= n_eq_rows <= n_rows <= FA_MAX_ROWS, n_eq_rows even;
 * - bounds_cached (bounds_prepared with a count) gives bitwise its results and status;
 * - a non-finite value anywhere in a call's inputs (a parameter field, s, s_dot,
 *   s_ddot) gives NONFINITE, or BAD_ARG where a mode or direction is also wrong:
 *   never OK nor another status (issue 21).  The one exception is the documented
 *   value margin_fmax = +inf ("no cap").  NAME_bounds_prepared's parameters are
 *   those NAME_prepare checked; its s and s_dot are checked on every call.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F(x) CAT(CAT(SCENE, _), x)
#define M(x) CAT(CAT(SCENE_UPPER, _), x)

#ifndef SCENE_REAL
#define SCENE_REAL double /* -DSCENE_REAL=float for a --single build */
#endif
typedef SCENE_REAL real;

typedef struct {
    const uint8_t *d;
    size_t n;
    size_t i;
} stream;

static int next_byte(stream *st)
{
    return st->i < st->n ? st->d[st->i++] : 0;
}

static double next_value(stream *st, double nominal, double lo, double hi)
{
    double v;
    uint8_t raw[8];
    int sel = next_byte(st), k;
    for (k = 0; k < 8; ++k) {
        raw[k] = (uint8_t)next_byte(st);
    }
    memcpy(&v, raw, sizeof v);
    switch (sel % 16) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 4.9e-324;
    case 4: return -2.2e-308;
    case 5: return 1.7e308;
    case 6: return -1.7e308;
    case 7: return 0.0;
    case 8: return lo;
    case 9: return hi;
    case 10: return lo - 1e-9 * (1.0 + fabs(lo));
    case 11: return hi + 1e-9 * (1.0 + fabs(hi));
    case 12: return -nominal;
    case 13: return nominal * (1.0 + (double)(raw[0] - 128) / 64.0);
    case 14: return lo + (hi - lo) * (double)raw[1] / 255.0;
    default: return v; /* any bit pattern */
    }
}

static int known(int st)
{
    return st >= 0 && st <= 7;
}

/* the status of a call with a non-finite input (issue 21) */
static int nonfinite_ok(int st)
{
    return st == 3 || st == 6;
}

static int finite_all(const real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

#define CHECK(c) do { if (!(c)) { fprintf(stderr, "property failed at %s:%d: %s (status %d)\n", \
    __FILE__, __LINE__, #c, status); abort(); } } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    F(params) p, d;
    stream st = { data, size, 0 };
    real *field = (real *)(void *)&p, *dfield = (real *)(void *)&d;
    const int nfield = (int)(sizeof p / sizeof(real));
    real s_min = 0, s_max = 1, s, sd, sdd;
    int i, k, n, ne, status = 0, mode, dir, bad_p = 0, bad_s;

    F(default_params)(&d);
    p = d;
    (void)F(range)(&d, &s_min, &s_max);
    for (i = 0; i < nfield; ++i) {
        if (next_byte(&st) & 1) {
            field[i] = (real)next_value(&st, dfield[i], -2.0 * fabs(dfield[i]), 2.0 * fabs(dfield[i]) + 1.0);
        }
    }
    s = (real)next_value(&st, 0.5 * (s_min + s_max), s_min, s_max);
    sd = (real)next_value(&st, 1.0, -5.0, 5.0);
    sdd = (real)next_value(&st, 1.0, -30.0, 30.0);
    mode = next_byte(&st) % 3; /* 2 is not a mode: BAD_ARG */
    dir = next_byte(&st) % 4 - 1; /* 2 is not a direction */
    for (i = 0; i < nfield; ++i) { /* a non-finite parameter (margin_fmax = +inf is a value: no cap) */
        if (!isfinite(field[i]) && !(&field[i] == &p.margin_fmax && field[i] > 0)) {
            bad_p = 1;
        }
    }
    bad_s = bad_p || !isfinite(s);

    status = F(check_params)(&p);
    CHECK(known(status));
    CHECK(!bad_p || nonfinite_ok(status));
    { /* the field at fault (check_params_field): check_params' status, a field that is there */
        int fld = -2;
        const char *name = 0;
        const int st0 = F(check_params)(&p);
        status = F(check_params_field)(&p, &fld);
        CHECK(status == st0 && nfield == M(NFIELDS));
        if (status == 3 || status == 5) {
            CHECK(fld >= 0 && fld < nfield && F(param_name)(fld, &name) == 0 && name != 0);
            /* NONFINITE: a field that is not, or (finite values whose sum overflows) the largest one
             * but margin_fmax, the last field */
            for (k = 0; status == 3 && isfinite(field[fld]) && k < nfield - 1; ++k) {
                CHECK(fabs(field[k]) <= fabs(field[fld]));
            }
        } else {
            CHECK(fld == -1);
        }
    }
    {
        real a, b;
        status = F(range)(&p, &a, &b);
        CHECK(known(status));
        CHECK(!bad_p || nonfinite_ok(status));
        if (status == 0) {
            CHECK(isfinite(a) && isfinite(b) && a < b);
        }
    }
    {
        real q[M(NQ)], dq[M(NQ)], ddq[M(NQ)];
        status = F(path)(&p, s, q, dq, ddq);
        CHECK(known(status));
        CHECK(!bad_s || nonfinite_ok(status));
        if (status == 0) {
            CHECK(finite_all(q, M(NQ)) && finite_all(dq, M(NQ)) && finite_all(ddq, M(NQ)));
        }
    }
    {
        real u1[M(NC)], u2[M(NC)], u3[M(NC)];
        status = F(phase)(&p, s, u1, u2, u3);
        CHECK(known(status));
        CHECK(!bad_s || nonfinite_ok(status));
        if (status == 0) {
            CHECK(finite_all(u1, M(NC)) && finite_all(u2, M(NC)) && finite_all(u3, M(NC)));
        }
        status = F(phase_alt)(&p, s, u1, u2);
        CHECK(known(status));
        CHECK(!bad_s || nonfinite_ok(status));
        if (status == 0) {
            CHECK(finite_all(u1, M(NC)) && finite_all(u2, M(NC)));
        }
    }
    {
        real slip[M(NSLIDE) + 1];
        status = F(slip)(&p, s, slip);
        CHECK(known(status));
        CHECK(!bad_s || nonfinite_ok(status));
        if (status == 0) {
            CHECK(finite_all(slip, M(NSLIDE)));
        }
    }
    {
        real pos[M(NCONTACT)][2], nrm[M(NCONTACT)][2];
        status = F(contacts)(&p, s, pos, nrm);
        CHECK(known(status));
        CHECK(!bad_s || nonfinite_ok(status));
        if (status == 0) {
            CHECK(finite_all(&pos[0][0], 2 * M(NCONTACT)) && finite_all(&nrm[0][0], 2 * M(NCONTACT)));
        }
    }
    {
        static const int zero = 0;
        real FA[M(FA_MAX_ROWS)][M(NC)];
        status = F(cone)(&p, s, dir, FA, &n, &ne);
        CHECK(known(status));
        CHECK(!bad_s || nonfinite_ok(status));
        CHECK(dir >= -1 && dir <= 1 ? 1 : status == 6);
        if (status == 0) {
            CHECK(n >= zero && ne >= 0 && ne <= n && n <= M(FA_MAX_ROWS) && ne % 2 == 0);
            CHECK(finite_all(&FA[0][0], n * M(NC)));
        }
    }
    {
        F(interval) iv[M(MAX_INTERVALS)];
        status = F(bounds)(&p, mode, s, sd, iv, &n);
        CHECK(known(status) || (status == M(LP_LIMIT) && p.margin_fmax > 0 && isfinite(p.margin_fmax)));
        if (mode == 2) {
            CHECK(status == 6);
        }
        CHECK(!(bad_s || !isfinite(sd)) || nonfinite_ok(status));
        if (status == 1) {
            CHECK(n == 0);
        }
        if (status == 0) {
            CHECK(n >= 1 && n <= M(MAX_INTERVALS));
            for (k = 0; k < n; ++k) {
                CHECK(isfinite(iv[k].lo) && isfinite(iv[k].hi) && iv[k].lo <= iv[k].hi);
                if (k > 0) {
                    CHECK(iv[k - 1].hi < iv[k].lo);
                }
            }
        }
    }
    {
        /* the counting call: bitwise the prepared call, at s and a few points after it (one count) */
        F(prepared) pp;
        cc_bounds_cache cache;
        memset(&cache, 0, sizeof cache);
        status = F(prepare)(&p, &pp);
        CHECK(!bad_p || nonfinite_ok(status));
        if (status == 0) {
            int j;
            for (j = 0; j < 4; ++j) {
                F(interval) a[M(MAX_INTERVALS)], b[M(MAX_INTERVALS)];
                int na = -1, nb = -1, sa, sb;
                const real sj = s + (real)j * (real)1e-3 * (pp.s_max - pp.s_min);
                sa = F(bounds_prepared)(&pp, mode, sj, sd, a, &na);
                sb = F(bounds_cached)(&pp, &cache, mode, sj, sd, b, &nb);
                CHECK(sa == sb && na == nb);
                CHECK((isfinite(sj) && isfinite(sd)) || nonfinite_ok(sa));
                if (sa == 0) {
                    CHECK(memcmp(a, b, sizeof a[0] * (size_t)na) == 0);
                }
            }
        }
    }
    {
        real qr[M(NQ_R)], dqr[M(NQ_R)], ddqr[M(NQ_R)];
        status = F(controls)(&p, s, sd, sdd, qr, dqr, ddqr);
        CHECK(known(status));
        CHECK(!(bad_s || !isfinite(sd) || !isfinite(sdd)) || nonfinite_ok(status));
        if (status == 0) {
            CHECK(finite_all(qr, M(NQ_R)) && finite_all(dqr, M(NQ_R)) && finite_all(ddqr, M(NQ_R)));
        }
    }
    {
        real a[2], b[2];
        F(params) c;
        status = F(case)(next_byte(&st) % 4 - 1, &c, a, b);
        CHECK(status == 0 || status == 6);
    }
    return 0;
}
