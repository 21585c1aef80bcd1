/*
 * Cost of NAME_bounds per call. Build with -DSCENE=name -include generated/name/name.h.
 * Usage: bench_bounds MODE REPS [P] -> prints ns per call (median of 9 runs) and a checksum;
 * P = 1: NAME_bounds_prepared on a NAME_prepare'd parameter set (run_points_prepared);
 * P = 2: NAME_bounds_cached on it, one cache over the whole walk (run_points_cached).
 * Phase points: a fixed grid over the path's range, s_dot in [-2, 2] with zeros.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F(x) CAT(CAT(SCENE, _), x)
#define NPTS 1000
#define NRUNS 9

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* the function under test: separate so callgrind can count it alone */
__attribute__((noinline)) double run_points(const F(params) *p, int mode, const double *s, const double *sd, int n)
{
    F(interval) iv[3];
    double acc = 0.0;
    int i, k;
    for (i = 0; i < n; ++i) {
        if (F(bounds)(p, mode, s[i], sd[i], iv, &k) == 0) {
            acc += iv[0].lo + iv[k - 1].hi;
        }
    }
    return acc;
}

__attribute__((noinline)) double run_points_prepared(const F(prepared) *p, int mode, const double *s, const double *sd,
                                                    int n)
{
    F(interval) iv[3];
    double acc = 0.0;
    int i, k;
    for (i = 0; i < n; ++i) {
        if (F(bounds_prepared)(p, mode, s[i], sd[i], iv, &k) == 0) {
            acc += iv[0].lo + iv[k - 1].hi;
        }
    }
    return acc;
}

__attribute__((noinline)) double run_points_cached(const F(prepared) *p, cc_bounds_cache *cache, int mode,
                                                  const double *s, const double *sd, int n)
{
    F(interval) iv[3];
    double acc = 0.0;
    int i, k;
    for (i = 0; i < n; ++i) {
        if (F(bounds_cached)(p, cache, mode, s[i], sd[i], iv, &k) == 0) {
            acc += iv[0].lo + iv[k - 1].hi;
        }
    }
    return acc;
}

int main(int argc, char **argv)
{
    static double s[NPTS], sd[NPTS], t[NRUNS];
    F(params) p;
    F(prepared) pp;
    cc_bounds_cache cache = { 0 };
    double s0, s1, acc = 0.0;
    int mode = argc > 1 ? atoi(argv[1]) : 0, reps = argc > 2 ? atoi(argv[2]) : 200, prep = argc > 3 ? atoi(argv[3]) : 0, r, i;
    F(default_params)(&p);
    F(prepare)(&p, &pp);
    F(range)(&p, &s0, &s1);
    for (i = 0; i < NPTS; ++i) {
        s[i] = s0 + (s1 - s0) * (i + 0.5) / NPTS;
        sd[i] = (i % 5 == 0) ? 0.0 : -2.0 + 4.0 * (double)((i * 7919) % 1000) / 999.0;
    }
    for (r = 0; r < NRUNS; ++r) {
        double t0 = now();
        int k;
        for (k = 0; k < reps; ++k) {
            acc += prep == 2 ? run_points_cached(&pp, &cache, mode, s, sd, NPTS)
                 : prep ? run_points_prepared(&pp, mode, s, sd, NPTS) : run_points(&p, mode, s, sd, NPTS);
        }
        t[r] = (now() - t0) / ((double)reps * NPTS) * 1e9;
    }
    qsort(t, NRUNS, sizeof t[0], cmp);
    printf("%.1f %.17g %lu %lu\n", t[NRUNS / 2], acc, cache.hits, cache.misses);
    return 0;
}
