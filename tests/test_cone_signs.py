"""The facets read off the triple products' signs (runtime/cc_cone.c, "facets
from the signs"; issue 12 item 6) against the enumeration they replace: the
library built as shipped and built with -DCC_CONE_USE_SIGNS=0 (every cone
enumerated) give bitwise the same bounds and statuses.  A cone's facets come
from the signs only when every determinant is clear of zero by TOL_SIGNS; the
near-degenerate cones below put a triple product on either side of that
margin.

- cone level, double and float: every cone of tests/test_cc_cone.py (random,
  pointed, rank 2, a line, a ray, zero and duplicated generators, half and
  whole space) and near-degenerate ones (a generator within 1e-13..1e-3 of a
  facet plane, nearly parallel pairs, an interior point close to a vertex),
  each walked in small steps, both modes and s_dot at rest; the intervals
  are also checked against the HiGHS LP on a sample (and everywhere in
  test_cc_cone.py).
- scene level: every bounds call of the paper's four plans (both cases, both
  modes) and the plans knot by knot; every shipped scene's bounds along its
  path (double and float): the two builds print them to the bit.
- the signs must be used (cc_bounds_cache counts each kind), or the tests fail;
  NAME_bounds_cached is NAME_bounds_prepared with that count.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parent.parent)]
import test_cc_cone as tc  # noqa: E402
from contactgen.api import api  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build" / "tests" / "cone_signs"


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
ENUM = ("-DCC_CONE_USE_SIGNS=0",)  # the test build: every cone enumerated


def result(status, n, out, precision):
    return status, n[0], b"".join(bits(out[i][j], precision) for i in range(n[0]) for j in range(2))


@pytest.mark.parametrize("precision", tc.PRECISIONS)
def test_the_signs_give_the_enumerations_bounds_to_the_bit(precision):
    ffi, _, _ = tc.lib(precision)
    signs = tc.fn(precision, "bounds_cached")  # as shipped, counting
    enum = tc.fn(precision, "bounds_cached", ENUM)
    tally, tally_enum = ffi.new("cc_bounds_cache *"), ffi.new("cc_bounds_cache *")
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
                got = result(signs(kin.k, vm, mode, sd, 20.0, tally, o1, n1), n1, o1, precision)
                ref = result(enum(kin.k, vm, mode, sd, 20.0, tally_enum, o2, n2), n2, o2, precision)
                if got != ref:
                    bad.append((label, t, mode, sd, ref[:2], got[:2]))
                if mode == 0 and t % 20 == 7 and label.startswith(("triangle", "quad", "pointed")):
                    edges = G[:, [1] + list(range(2, n))] if slip[0] > 0 else G[:, [0] + list(range(2, n))]
                    r = tc.lp_interval(edges, v, sd, 20.0)
                    if r is not None and r[1] - r[0] > 1e-5 and got[0] == 0:
                        lp_checked += 1
                        assert tc.close(o1[0][0], r[0], precision) and tc.close(o1[0][1], r[1], precision), (
                            f"{label} t={t}: {o1[0][0]}, {o1[0][1]}, LP {r}"
                        )
    assert not bad, f"{precision}: {len(bad)} of {calls} calls differ, e.g. {bad[:4]}"
    assert lp_checked >= 5, lp_checked
    # the signs decide most cones (the walks are mostly generic), not the degenerate ones
    assert tally.hits > 0.4 * calls and tally.misses > 50, (tally.hits, tally.misses, calls)
    assert tally_enum.hits == 0 and tally_enum.misses == tally.hits + tally.misses


@pytest.mark.parametrize("precision", tc.PRECISIONS)
def test_random_cones_of_three_to_eight_generators(precision):
    """Generic cones of every size (3, 5 and 6 through the loop, 4 unrolled, 7 and 8 past
    the signs; at rest a cone of each direction), pointed, whole space and in between,
    with generators of mixed lengths (1e-3 to 1e3)."""
    ffi, _, _ = tc.lib(precision)
    signs, enum = tc.fn(precision, "bounds_cached"), tc.fn(precision, "bounds_cached", ENUM)
    tally, tally_enum = ffi.new("cc_bounds_cache *"), ffi.new("cc_bounds_cache *")
    o1, n1, o2, n2 = ffi.new(f"{precision}[3][2]"), ffi.new("int *"), ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    rng = np.random.default_rng(8)
    bad, calls, by_n = 0, 0, {}
    for trial in range(3000):
        nc, sliding = 2 + trial % 3, trial % 2 == 1  # 2 to 4 contacts, the first sliding or fixed
        G = rng.normal(size=(3, 2 * nc)) + [[0], [0], [rng.choice([0.0, 1.0, 3.0])]]
        G *= 10.0 ** rng.uniform(-3, 3, size=2 * nc)
        slide = [0] + [-1] * (nc - 1) if sliding else [-1] * nc
        kin = tc.Kin(precision, G, slide=slide, slip=[float(rng.choice([-1.0, 1.0]))] if sliding else None)
        for _ in range(2):
            v = rng.normal(size=(3, 3))
            if rng.uniform() < 0.5:
                v[2] = G @ rng.uniform(0, 1, 2 * nc) - v[0] * 0.2
            vm = tc.vmat(precision, v)
            for mode, sd in ((0, 0.5), (1, 0.0)):
                h0 = tally.hits
                got = result(signs(kin.k, vm, mode, sd, 20.0, tally, o1, n1), n1, o1, precision)
                ref = result(enum(kin.k, vm, mode, sd, 20.0, tally_enum, o2, n2), n2, o2, precision)
                calls += 1
                bad += got != ref
                if mode == 0:  # one cone of 2 nc - sliding generators
                    n = 2 * nc - sliding
                    by_n[n] = by_n.get(n, 0) + (tally.hits - h0)
    assert bad == 0, f"{bad} of {calls} calls differ"
    assert all(by_n[n] > 0 for n in (3, 4, 5, 6)) and by_n[7] == 0 and by_n[8] == 0, by_n
    assert tally_enum.hits == 0


@pytest.mark.parametrize("precision", tc.PRECISIONS)
def test_tiny_and_huge_generators(precision):
    """Lengths where a pair's |g_i x g_j|^2 underflows (or overflows) while the triple
    products do not: the signs must step aside (SIGNS_LEN_MIN, SIGNS_LEN_MAX) and the
    call enumerate.  A pointed cone in which a(s'') = (0, 0, s'' - 1) lies for s'' >= 1,
    at every scale, and random cones scaled over the precision's range."""
    ffi, _, _ = tc.lib(precision)
    signs, enum = tc.fn(precision, "bounds_cached"), tc.fn(precision, "bounds_cached", ENUM)
    o1, n1, o2, n2 = ffi.new(f"{precision}[3][2]"), ffi.new("int *"), ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    span = 36 if precision == "float" else 300
    pyramid = np.array([[1, 0, 1], [0, 1, 1], [-1, 0, 1], [0, -1, 1.0]]).T
    vm = tc.vmat(precision, np.array([[0, 0, 1.0], [0, 0, 0], [0, 0, -1.0]]))
    for e in range(-span, span + 1, 2):
        kin = tc.Kin(precision, pyramid * 10.0**e, slide=[-1, -1])
        tally = ffi.new("cc_bounds_cache *")
        got = result(signs(kin.k, vm, 0, 1.0, 20.0, tally, o1, n1), n1, o1, precision)
        ref = result(enum(kin.k, vm, 0, 1.0, 20.0, ffi.NULL, o2, n2), n2, o2, precision)
        assert got == ref, (e, got[:2], ref[:2], o1[0][0], o1[0][1], o2[0][0], o2[0][1])
        if abs(e) <= 4:  # the range the signs serve, and the exact answer
            assert tally.hits == 1 and got[0] == 0 and o1[0][0] == 1.0 and o1[0][1] == 20.0, (e, tally.hits)
    rng = np.random.default_rng(21)
    bad, tally = [], ffi.new("cc_bounds_cache *")
    for trial in range(1500):
        e = rng.uniform(-span, span)
        G = (rng.normal(size=(3, 4)) + [[0], [0], [2.0]]) * 10.0**e
        kin = tc.Kin(precision, G, slide=[-1, -1])
        v = rng.normal(size=(3, 3)) * 10.0**e
        v[2] = G @ rng.uniform(0, 1, 4) - v[0] * 0.2
        vm = tc.vmat(precision, v)
        for mode, sd in ((0, 0.5), (1, 0.0)):
            got = result(signs(kin.k, vm, mode, sd, 20.0, tally, o1, n1), n1, o1, precision)
            ref = result(enum(kin.k, vm, mode, sd, 20.0, ffi.NULL, o2, n2), n2, o2, precision)
            if got != ref:
                bad.append((round(e, 1), mode, got[:2], ref[:2]))
    assert not bad, f"{len(bad)} differ, e.g. {bad[:4]}"
    assert tally.hits > 500 and tally.misses > 500, (tally.hits, tally.misses)


HARNESS = r"""
#include <stdio.h>
#include <string.h>
#include "cc_phase.h"
#include "paper_pr.h"

static cc_knot t1[65536], w1[65536];
typedef struct { paper_pr_cc_cctx c; unsigned long long *h; } hashed_ctx;

static unsigned long long fnv(unsigned long long h, const void *p, size_t n)
{
    const unsigned char *b = (const unsigned char *)p;
    while (n--) { h ^= *b++; h *= 1099511628211ULL; }
    return h;
}

/* every call's status and intervals hashed in the order the plan makes them */
static int hashed(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const hashed_ctx *b = (const hashed_ctx *)ctx;
    int st = paper_pr_cc_bounds_cached(&b->c, s, sd, lohi, n);
    *b->h = fnv(*b->h, &st, sizeof st);
    *b->h = fnv(*b->h, n, sizeof *n);
    if (st == 0) *b->h = fnv(*b->h, lohi, sizeof(double) * 2 * (size_t)*n);
    return st;
}

int main(void)
{
    int icase, mode;
    for (icase = 0; icase < 2; ++icase) {
        for (mode = 0; mode < 2; ++mode) {
            paper_pr_params p; paper_pr_prepared pp; cc_bounds_cache tally; hashed_ctx b;
            unsigned long long h = 14695981039346656037ULL;
            cc_config cfg; cc_result r; double start[2], goal[2], s0, s1; int st;
            memset(&tally, 0, sizeof tally);
            paper_pr_case(icase, &p, start, goal);
            paper_pr_range(&p, &s0, &s1);
            if (paper_pr_prepare(&p, &pp) != 0) return 2;
            b.c.pp = &pp; b.c.mode = mode; b.c.cache = &tally; b.h = &h;
            cc_config_default(&cfg, s0, s1, 1e-3);
            st = cc_plan(&cfg, hashed, &b, start[0], start[1], goal[0], goal[1], t1, 65536, w1, 65536, &r);
            printf("plan %d %d status %d knots %d calls-hash %016llx knots-hash %016llx signs %lu enumerated %lu\n",
                   icase, mode, st, r.n_knots, h, fnv(14695981039346656037ULL, t1, sizeof(cc_knot) * (size_t)r.n_knots),
                   tally.hits, tally.misses);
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

static unsigned long long fnv(unsigned long long h, const void *p, size_t n)
{
    const unsigned char *b = (const unsigned char *)p;
    while (n--) { h ^= *b++; h *= 1099511628211ULL; }
    return h;
}

int main(void)
{
    F(params) p; F(prepared) pp; cc_bounds_cache tally; int icase, mode, i;
    unsigned long long h = 14695981039346656037ULL;
    long calls = 0;
    memset(&tally, 0, sizeof tally);
    for (icase = -1; icase < NCASES; ++icase) {
        SREAL start[2], goal[2], s0, s1;
        if (icase < 0) F(default_params)(&p); else F(case)(icase, &p, start, goal);
        if (F(prepare)(&p, &pp) != 0 || F(range)(&p, &s0, &s1) != 0) continue;
        for (mode = 0; mode < 2; ++mode) {
            for (i = -20; i < 4020; ++i) { /* a walk over the range and a little beyond */
                F(interval) a[3]; int na = -1, sa;
                SREAL s = s0 + (s1 - s0) * (SREAL)i / (SREAL)4000;
                SREAL sd = (i % 5 == 0) ? (SREAL)0 : (SREAL)(2.5 * ((i * 7919) % 1000) / 999.0 - 1.25);
                sa = F(bounds_cached)(&pp, &tally, mode, s, sd, a, &na);
                ++calls;
                h = fnv(h, &sa, sizeof sa);
                h = fnv(h, &na, sizeof na);
                if (sa == 0) h = fnv(h, a, sizeof a[0] * (size_t)na);
            }
        }
    }
    printf("walk calls %ld hash %016llx signs %lu enumerated %lu\n", calls, h, tally.hits, tally.misses);
    return 0;
}
"""


def build(name, src, extra):
    """Built twice, as shipped and with every cone enumerated: the two outputs, split in words."""
    BUILD.mkdir(parents=True, exist_ok=True)
    c = BUILD / f"{name}.c"
    c.write_text(src)
    runtime = sorted(str(p) for p in (ROOT / "runtime").glob("cc_*.c"))
    outs = []
    for tag, flags in (("signs", []), ("enum", list(ENUM))):
        exe = BUILD / f"{name}_{tag}"
        subprocess.run(
            ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-Iruntime"]
            + flags
            + extra
            + [str(c)]
            + runtime
            + ["-lm", "-o", str(exe)],
            cwd=ROOT,
            check=True,
        )
        outs.append(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)
    return outs


@pytest.mark.slow
def test_paper_plans_every_call_and_the_plans_are_bitwise_the_enumerations():
    signs, enum = build("plans", HARNESS, ["-Igenerated/paper_pr", "generated/paper_pr/paper_pr.c"])
    a = [ln.split() for ln in signs.splitlines() if ln.startswith("plan")]
    b = [ln.split() for ln in enum.splitlines() if ln.startswith("plan")]
    assert len(a) == 4 and len(b) == 4, (signs, enum)
    for fa, fb in zip(a, b):
        assert fa[:11] == fb[:11], (signs, enum)  # status, knots, every call and every knot to the bit
        assert int(fa[4]) == 0 and int(fa[6]) > 100, signs
        hits, enumerated = int(fa[12]), int(fa[14])
        assert hits > 0.5 * (hits + enumerated), signs  # the plans' cones: mostly decided by the signs
        assert int(fb[12]) == 0, enum


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32", "paper_rr", "squeeze"])
def test_every_scene_walk_is_bitwise_the_enumerations(scene):
    hdr = ROOT / "generated" / scene / f"{scene}.h"
    ncases = api.header_macros(hdr)[f"{scene.upper()}_NCASES"]
    real = "float" if scene.endswith("_f32") else "double"
    signs, enum = build(
        f"walk_{scene}",
        WALK_C,
        [
            f"-DSCENE={scene}",
            f"-DNCASES={ncases}",
            f"-DSREAL={real}",
            "-include",
            str(hdr),
            f"-Igenerated/{scene}",
            f"generated/{scene}/{scene}.c",
        ],
    )
    fa, fb = signs.split(), enum.split()
    assert fa[:5] == fb[:5], (signs, enum)  # the calls and the hash of every result
    calls, hits, enumerated = int(fa[2]), int(fa[6]), int(fa[8])
    assert calls > 10000 and hits > 0.5 * (hits + enumerated), signs
    assert int(fb[6]) == 0, enum
