"""The warm start of the bounds (runtime/cc_bounds_cache.h, issue 12 item 6):
NAME_bounds_cached / cc_cone_bounds_cached give bitwise the results of the
uncached calls, and the plans made through the cached adaptor are bitwise the
plans of today's prepared adaptor.  (The cache keeps a cone's facets with the
signs of its generators' triple products; a later cone with the same signs,
each clear of zero by TOL_WARM, gets them without the enumeration.  The
near-degenerate cones below put a triple product on either side of that
margin.)

- cone level, double and float: every cone of tests/test_cc_cone.py (random,
  pointed, rank 2, a line, a ray, zero and duplicated generators, half and
  whole space) and near-degenerate ones (a generator within 1e-13..1e-3 of a
  facet plane, nearly parallel pairs, an interior point close to a vertex),
  each walked in small steps with one cache for all of them, both modes and
  s_dot at rest; the cached intervals are also checked against the HiGHS LP
  on a sample (the uncached ones are in test_cc_cone.py).
- scene level: every bounds call of the paper's four plans (both cases, both
  modes) answered both ways and compared, the two plans compared knot by knot;
  every shipped scene's bounds along its path (double and float).
The cache must also be used (hits counted), or the tests fail.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parent.parent)]
import test_cc_cone as tc  # noqa: E402
from codegen import api  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build" / "tests" / "bounds_cache"


def bits(x, precision):
    return np.array([x], dtype=np.float32 if precision == "float" else np.float64).tobytes()


def near_degenerate(rng):
    """(label, 3 x 4 generators): pointed cones with a generator close to a facet plane, etc."""
    out = []
    for eps in (1e-13, 1e-10, 1e-8, 1e-6, 1e-4, 1e-3):
        a, b, c = rng.normal(size=(3, 3)) + np.array([0, 0, 3.0])
        d = 0.5 * (a + b) + eps * np.cross(a, b) / np.linalg.norm(np.cross(a, b))  # near the plane of a, b
        out.append((f"near-facet-{eps:g}", np.array([a, b, c, d]).T))
        out.append((f"near-parallel-{eps:g}", np.array([a, b, c, a + eps * rng.normal(size=3)]).T))
        m = (a + b + c) / 3
        out.append((f"interior-near-vertex-{eps:g}", np.array([a, b, c, a + eps * (m - a)]).T))
    for i in range(4):  # a triangle and an interior point; a quadrilateral
        a, b, c = rng.normal(size=(3, 3)) * 0.5 + np.array([0, 0, 2.0])
        out.append((f"triangle-interior-{i}", np.array([a, b, c, (a + b + c) / 3 + 0.05 * rng.normal(size=3)]).T))
        q = np.array([[1, 0, 2], [0, 1, 2], [-1, 0, 2], [0, -1, 2]], float) + 0.2 * rng.normal(size=(4, 3))
        out.append((f"quad-{i}", q.T))
    out.append(("whole-space-4", np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, -1, -1.0]]).T))
    out.append(("whole-space-4-thin", np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1e-7], [-1, -1, -1e-7]]).T))
    return out


def walk_cases():
    rng = np.random.default_rng(12)
    cases = tc.EVEN + near_degenerate(rng)
    # six generators (consistent mode at rest: every contact sticking), and eight (never cached)
    for i in range(3):
        cases.append((f"six-{i}", rng.normal(size=(3, 6)) + np.array([[0], [0], [2.0]])))
    cases.append(("eight", rng.normal(size=(3, 8)) + np.array([[0], [0], [2.0]])))
    return cases


WALK = walk_cases()


@pytest.mark.parametrize("precision", tc.PRECISIONS)
def test_cached_cone_bounds_are_bitwise_the_uncached(precision):
    ffi, _, _ = tc.lib(precision)
    bounds = tc.fn(precision, "bounds")
    cached = tc.fn(precision, "bounds_cached")
    cache = ffi.new("cc_bounds_cache *")  # zeroed: empty; one cache for every cone below
    o1, n1 = ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    o2, n2 = ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    rng = np.random.default_rng(5)
    bad, lp_checked, calls = [], 0, 0
    for label, G0 in WALK:
        n = G0.shape[1]
        ncontact = n // 2
        dG = rng.normal(size=G0.shape) * 0.02 * (np.abs(G0).max() + 1e-30)
        if label.startswith(("near-", "interior-", "whole-space-4-thin")):
            dG *= 1e-9  # stay near the degeneracy
        v0, dv = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)) * 0.05
        slide = [0] + [-1] * (ncontact - 1) if ncontact > 0 else []
        steps = 60
        for t in range(steps):
            G = G0 + dG * (t / steps)
            v = v0 + dv * (t / steps)
            if t % 3 == 0:  # some points surely feasible
                v[2] = G @ rng.uniform(0, 1, n) - v[0] * 0.3 - v[1]
            slip = [float(np.sin(0.2 * t + 0.3))]
            kin = tc.Kin(precision, G, slide=slide, slip=slip)
            vm = tc.vmat(precision, v)
            for mode, sd in ((0, 1.1), (0, 0.0), (1, 0.7), (1, -0.7), (1, 0.0)):
                calls += 1
                s1 = bounds(kin.k, vm, mode, sd, 20.0, o1, n1)
                s2 = cached(kin.k, vm, mode, sd, 20.0, cache, o2, n2)
                got = (s2, n2[0], b"".join(bits(o2[i][j], precision) for i in range(n2[0]) for j in range(2)))
                ref = (s1, n1[0], b"".join(bits(o1[i][j], precision) for i in range(n1[0]) for j in range(2)))
                if got != ref:
                    bad.append((label, t, mode, sd, ref[:2], got[:2]))
                if mode == 0 and t % 20 == 7 and label.startswith(("triangle", "quad", "pointed")):
                    edges = G[:, [1] + list(range(2, n))] if slip[0] > 0 else G[:, [0] + list(range(2, n))]
                    r = tc.lp_interval(edges, v, sd, 20.0)
                    if r is not None and r[1] - r[0] > 1e-5 and s2 == 0:
                        lp_checked += 1
                        assert tc.close(o2[0][0], r[0], precision) and tc.close(o2[0][1], r[1], precision), \
                            f"{label} t={t}: cached {o2[0][0]}, {o2[0][1]}, LP {r}"
    assert not bad, f"{precision}: {len(bad)} of {calls} calls differ, e.g. {bad[:4]}"
    assert lp_checked >= 5, lp_checked
    # the cache is used (the walks are mostly generic) and refilled (the degenerate ones)
    assert cache.hits > 0.4 * calls and cache.misses > 50, (cache.hits, cache.misses, calls)


@pytest.mark.parametrize("precision", tc.PRECISIONS)
def test_a_stale_or_foreign_cache_is_never_wrong(precision):
    """A cache filled by one cone and used by another (a different scene, a jump in s):
    the entry fails its check and the call enumerates."""
    ffi, _, _ = tc.lib(precision)
    bounds, cached = tc.fn(precision, "bounds"), tc.fn(precision, "bounds_cached")
    rng = np.random.default_rng(8)
    o1, n1, o2, n2 = ffi.new(f"{precision}[3][2]"), ffi.new("int *"), ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    bad = 0
    for trial in range(300):
        cache = ffi.new("cc_bounds_cache *")
        for G in (rng.normal(size=(3, 4)) + [[0], [0], [2.0]], rng.normal(size=(3, 4)) + [[0], [0], [2.0]],
                  rng.normal(size=(3, 4))):
            kin = tc.Kin(precision, G)
            v = rng.normal(size=(3, 3))
            v[2] = G @ rng.uniform(0, 1, 4) - v[0] * 0.2
            vm = tc.vmat(precision, v)
            s1 = bounds(kin.k, vm, 0, 0.5, 20.0, o1, n1)
            s2 = cached(kin.k, vm, 0, 0.5, 20.0, cache, o2, n2)
            same = s1 == s2 and n1[0] == n2[0] and all(
                bits(o1[i][j], precision) == bits(o2[i][j], precision) for i in range(n1[0]) for j in range(2))
            bad += not same
    assert bad == 0


HARNESS = r"""
#include <stdio.h>
#include <string.h>
#include "cc_phase.h"
#include "paper_pr.h"

static cc_knot t1[65536], w1[65536], t2[65536], w2[65536];
typedef struct { paper_pr_cc_cctx c; paper_pr_cc_pctx p; long *count; } both_ctx; /* count: calls, differing */

/* every call answered both ways and compared bit by bit; the plan uses the cached answer */
static int both(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const both_ctx *b = (const both_ctx *)ctx;
    double ref[CC_MAX_INTERVALS][2] = { { 0 } };
    int nref = -1, st, sref;
    st = paper_pr_cc_bounds_cached(&b->c, s, sd, lohi, n);
    sref = paper_pr_cc_bounds_prepared(&b->p, s, sd, ref, &nref);
    ++b->count[0];
    if (st != sref || *n != nref || (st == 0 && memcmp(lohi, ref, sizeof(double) * 2 * (size_t)nref) != 0)) {
        ++b->count[1];
    }
    return st;
}

int main(void)
{
    int icase, mode;
    for (icase = 0; icase < 2; ++icase) {
        for (mode = 0; mode < 2; ++mode) {
            paper_pr_params p; paper_pr_prepared pp; cc_bounds_cache cache; both_ctx b; long count[2] = { 0, 0 };
            cc_config cfg; cc_result r1, r2; double start[2], goal[2], s0, s1; int st1, st2;
            memset(&cache, 0, sizeof cache);
            paper_pr_case(icase, &p, start, goal);
            paper_pr_range(&p, &s0, &s1);
            if (paper_pr_prepare(&p, &pp) != 0) return 2;
            b.c.pp = &pp; b.c.mode = mode; b.c.cache = &cache; b.p.pp = &pp; b.p.mode = mode;
            b.count = count;
            cc_config_default(&cfg, s0, s1, 1e-3);
            st1 = cc_plan(&cfg, both, &b, start[0], start[1], goal[0], goal[1], t1, 65536, w1, 65536, &r1);
            st2 = cc_plan(&cfg, paper_pr_cc_bounds_prepared, &b.p, start[0], start[1], goal[0], goal[1],
                          t2, 65536, w2, 65536, &r2);
            printf("plan %d %d status %d %d knots %d %d same %d calls %ld differ %ld hits %lu misses %lu\n",
                   icase, mode, st1, st2, r1.n_knots, r2.n_knots,
                   st1 == st2 && r1.n_knots == r2.n_knots
                       && memcmp(t1, t2, sizeof(cc_knot) * (size_t)r1.n_knots) == 0,
                   count[0], count[1], cache.hits, cache.misses);
        }
    }
    return 0;
}
"""

WALK_C = r"""
#include <stdio.h>
#include <string.h>
#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F(x) CAT(CAT(SCENE, _), x)

int main(void)
{
    F(params) p; F(prepared) pp; cc_bounds_cache cache; int icase, mode, i;
    long calls = 0, differ = 0;
    memset(&cache, 0, sizeof cache);
    for (icase = -1; icase < NCASES; ++icase) {
        SREAL start[2], goal[2], s0, s1;
        if (icase < 0) F(default_params)(&p); else F(case)(icase, &p, start, goal);
        if (F(prepare)(&p, &pp) != 0 || F(range)(&p, &s0, &s1) != 0) continue;
        for (mode = 0; mode < 2; ++mode) {
            for (i = -20; i < 4020; ++i) { /* a walk over the range and a little beyond */
                F(interval) a[3], b[3]; int na = -1, nb = -1, sa, sb;
                SREAL s = s0 + (s1 - s0) * (SREAL)i / (SREAL)4000;
                SREAL sd = (i % 5 == 0) ? (SREAL)0 : (SREAL)(2.5 * ((i * 7919) % 1000) / 999.0 - 1.25);
                sa = F(bounds_prepared)(&pp, mode, s, sd, a, &na);
                sb = F(bounds_cached)(&pp, &cache, mode, s, sd, b, &nb);
                ++calls;
                if (sa != sb || na != nb || (sa == 0 && memcmp(a, b, sizeof a[0] * (size_t)na) != 0)) ++differ;
            }
        }
    }
    printf("walk calls %ld differ %ld hits %lu misses %lu\n", calls, differ, cache.hits, cache.misses);
    return 0;
}
"""


def build(name, src, extra):
    BUILD.mkdir(parents=True, exist_ok=True)
    c = BUILD / f"{name}.c"
    c.write_text(src)
    exe = BUILD / name
    runtime = sorted(str(p) for p in (ROOT / "runtime").glob("cc_*.c"))
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-Iruntime"] + extra +
                   [str(c)] + runtime + ["-lm", "-o", str(exe)], cwd=ROOT, check=True)
    return subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout


@pytest.mark.slow
def test_paper_plans_every_call_and_the_plans_are_bitwise_the_same():
    out = build("plans", HARNESS,
                ["-Igenerated/paper_pr", "generated/paper_pr/paper_pr.c"])
    lines = [ln.split() for ln in out.splitlines() if ln.startswith("plan")]
    assert len(lines) == 4, out
    for f in lines:
        st1, st2, same, calls, differ, hits = int(f[4]), int(f[5]), int(f[10]), int(f[12]), int(f[14]), int(f[16])
        assert st1 == 0 and st2 == 0, out
        assert same == 1 and differ == 0, out
        assert calls > 1000 and hits > 0.5 * calls, out  # the plans' calls walk s: mostly warm


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32", "paper_rr", "squeeze"])
def test_every_scene_cached_walk_is_bitwise_the_prepared(scene):
    hdr = ROOT / "generated" / scene / f"{scene}.h"
    ncases = api.header_macros(hdr)[f"{scene.upper()}_NCASES"]
    real = "float" if scene.endswith("_f32") else "double"
    out = build(f"walk_{scene}", WALK_C, [f"-DSCENE={scene}", f"-DNCASES={ncases}", f"-DSREAL={real}",
                                          "-include", str(hdr), f"-Igenerated/{scene}",
                                          f"generated/{scene}/{scene}.c"])
    f = out.split()
    calls, differ, hits = int(f[2]), int(f[4]), int(f[6])
    assert differ == 0, out
    assert hits > 0.5 * calls, out
