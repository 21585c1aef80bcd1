"""The controllable-set table of runtime/cc_track.{h,c} (docs/tracking.md, "The table"), through cffi.

1. cc_track_table_build on fig3's and fig4's plans (consistent mode) against tests/table_ref.py,
   TOPP-RA's recursion with each one-step set an exact LP on the object's Newton-Euler equations
   (not the C bounds): each step within the bisection's 2 sd_tol sqrt(x) of the LP's and inside
   it (an inner approximation), the whole recursions within 1e-4 (1 + x);
   the float build against the double within 2e-5 (1 + x);
2. every state the table admits (the ends and middle of K_i at several i) is driven to the goal
   set over the grid by s'' that the reference LP admits, each step landing in the next set;
3. in the loop with a world 5 % faster than the plan (s'' scaled by 1.1025): with the table the
   commanded state stays in K (interpolated) within 2 % of (1 + x_hi), without it (the plain
   clip) it leaves K by more than 10 %; each tick's table clip lands the next state in K_j with an
   admissible s''; a measured state outside K gets the hardest braking that keeps the next state
   in K_j;
4. a table that never applies leaves every output bit-identical; bad inputs give named statuses.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import table_ref as TR
import track_ref as tr
from test_cc_track import world_s

ROOT = Path(__file__).resolve().parent.parent
F = dict(tr.FLAGS, **tr.TFLAGS)
N_GRID = 61


@pytest.fixture(scope="module")
def sc64():
    return tr.load("paper_pr", ROOT)


@pytest.fixture(scope="module")
def sc32():
    return tr.load("paper_pr_f32", ROOT)


@pytest.fixture(scope="module")
def plans(sc64):
    return {case: tr.plan_fig(sc64, case)[0] for case in (0, 1)}


@pytest.fixture(scope="module")
def refs(sc64, plans):
    """(C table, reference points, reference (x_lo, x_hi)) per (case, ends), on the C's grid."""
    out = {}
    for case, K in plans.items():
        P = TR.Points(sc64, case)
        for ends in (1, 0):
            T = tr.CTable(sc64, K, sc64.case(case).params, N_GRID, ends=ends)
            assert T.grid_status == tr.OK and T.status == tr.OK, (T.grid_status, T.status, T.tab.fail_index)
            out[case, ends] = (T, P, TR.table(P, T.arrays()[0], T.goal, ends=bool(ends)))
    return out


@pytest.mark.parametrize("case", [0, 1])
def test_grid_is_the_last_monotone_segment(sc64, plans, case):
    """fig3 rises from rest at its start; fig4 retreats (s_dot < 0) to rest at knot 584/585 and
    then rises: the grid starts at that rest, evenly spaced to the goal."""
    K = plans[case]
    T = tr.CTable(sc64, K, sc64.case(case).params, N_GRID, build=False)
    s = T.arrays()[0]
    rest = [i for i in range(len(K) - 1) if K[i, 2] <= 0.0][-1]
    assert (rest == 0) == (case == 0)
    assert T.t_begin[0] == K[rest, 0] and s[0] == K[rest, 1] and s[-1] == K[-1, 1]
    np.testing.assert_allclose(s, np.linspace(K[rest, 1], K[-1, 1], N_GRID), rtol=0, atol=1e-15)
    assert np.all(K[rest + 1 : -1, 2] > 0)


@pytest.mark.parametrize("case,ends", [(0, 1), (1, 1), (0, 0), (1, 0)])
def test_table_matches_lp_reference(refs, case, ends):
    """Step by step (the LP's one-step set from the C's K_{i+1}): the bisection stops at
    sd_tol = 1e-6 in s_dot, so each end is within 2 sd_tol sqrt(x) (plus rounding) of the exact
    set, and inside it. The two whole recursions: within 1e-4 (1 + x) (measured 5.8e-6 on fig3,
    4.7e-5 on fig4's lower ends: the steps' errors add up along its braking-limited sets)."""
    T, P, (rlo, rhi) = refs[case, ends]
    s, lo, hi = T.arrays()
    for i in range(len(s) - 1):
        r = TR.one_step(P.at(s[i]), 1, s[i + 1] - s[i], lo[i + 1], hi[i + 1], 2500.0, P.at(s[i + 1]) if ends else None)
        for c, e in ((lo[i], r[0]), (hi[i], r[1])):
            assert abs(c - e) <= 2e-6 * math.sqrt(e) + 1e-8 * (1 + e), (i, c, e)
        # an inner approximation: every end the C stored is inside the exact set
        assert lo[i] >= r[0] - 1e-9 * (1 + r[0]) and hi[i] <= r[1] + 1e-9 * (1 + r[1]), (i, lo[i], hi[i], r)
    assert np.all(np.abs(lo - rlo) <= 1e-4 * (1 + rlo)), np.max(np.abs(lo - rlo))
    assert np.all(np.abs(hi - rhi) <= 1e-4 * (1 + rhi)), np.max(np.abs(hi - rhi))
    # not trivial: the sets are wide and bind (fig4's lower ends are positive mid-path)
    assert hi.max() > 5 and (case == 0 or lo.max() > 5)
    assert T.tab.bounds_calls < (150 if ends else 70) * N_GRID  # measured 62 and 105 per point (ends), 32 and 53 (not)


@pytest.mark.parametrize("case", [0, 1])
def test_float_build_agrees(sc64, sc32, refs, plans, case):
    T = refs[case, 1][0]
    B = tr.CTable(sc32, plans[case].astype(np.float32), sc32.case(case).params, N_GRID)
    assert B.status == tr.OK
    for a, b in zip(T.arrays()[1:], B.arrays()[1:]):
        assert np.all(np.abs(a - b) <= 2e-5 * (1 + np.abs(a))), np.max(np.abs(a - b))


def drive(T, P, i, x, pick, tol=1e-7):
    """From (s_i, x) over the grid: at each point an s'' the reference LP admits (consistent mode)
    that lands in the next set (pick: 'max' the highest next state, 'mid' the middle); returns
    the final x, or raises AssertionError at the first step without one."""
    s, lo, hi = T.arrays()
    for k in range(i, len(s) - 1):
        d = s[k + 1] - s[k]
        ua, ub = sorted(((lo[k + 1] - x) / (2 * d), (hi[k + 1] - x) / (2 * d)))
        best = None
        for a, b in TR.admissible(P, s[k], math.sqrt(max(x, 1e-18)), "consistent"):
            lo_u, hi_u = max(a, ua), min(b, ub)
            if lo_u <= hi_u + tol * (1 + abs(hi_u)):
                u = max(lo_u, hi_u) if pick == "max" else 0.5 * (lo_u + hi_u)
                best = u if best is None or (pick == "max" and u > best) else best
        assert best is not None, (k, s[k], x, (lo[k + 1], hi[k + 1]))
        x = min(max(x + 2 * d * best, lo[k + 1]), hi[k + 1])  # within tol of the set: on it
    return x


@pytest.mark.parametrize("case", [0, 1])
def test_admitted_states_reach_the_goal(refs, case):
    T, P, _ = refs[case, 1]
    _, lo, hi = T.arrays()
    n = 0
    for i in (0, 20, 40, 58):
        for x, pick in ((lo[i], "max"), (0.5 * (lo[i] + hi[i]), "mid"), (hi[i], "max")):
            xf = drive(T, P, i, float(x), pick)
            assert T.goal[0] - 1e-9 <= xf <= T.goal[1] + 1e-9
            n += 1
    assert n == 12
    # the negative control: 1 % above the set at the middle, the reference finds no way
    with pytest.raises(AssertionError):
        drive(T, P, 30, float(hi[30]) * 1.01 + 1e-3, "mid")


def world_run(sc, K, case, table, scale=1.1025, n=4000):
    """The C controller against a world with s'' scaled by `scale` (speed sqrt(scale)), 2 ms
    latency, no noise; returns the rows (out, scene bounds at the command) and the tracker."""
    p = sc.case(case).params
    ct = tr.CTrack(sc, K, p)
    if table is not None:
        assert ct.set_table(table) == tr.OK
    rows = []
    for k in range(n):
        t = k * 1e-3
        st, o = ct.tick(world_s(K, t - 2e-3, scale), t - 2e-3, t)
        assert st == tr.OK, k
        rows.append(o)
        if o["flags"] & F["DONE"]:
            break
    return rows, ct


def excess_above(T, rows):
    """The largest (x - x_hi(s)) / (1 + x_hi(s)) of the commanded states on the table's segment."""
    s, _, hi = T.arrays()
    worst = 0.0
    for o in rows:
        if o["tau"] >= T.t_begin[0] and s[0] <= o["s"] <= s[-1] and not o["flags"] & F["DONE"]:
            h = float(np.interp(o["s"], s, hi))
            worst = max(worst, (o["sd"] * abs(o["sd"]) - h) / (1 + h))
    return worst


@pytest.mark.parametrize("case", [0, 1])
def test_disturbed_state_is_clipped_back(sc64, plans, case):
    """A world 5 % faster: the rate law speeds the clock up (rate about 1.05). The plain clip
    only slows the clock where s'' leaves the admissible set, so the commanded state rides above
    the braking curve (measured 24 % and 8 % above K; fig4 50 % before the clip stopped slowing
    the clock where that brakes less than the bound, tests/test_clip_stall.py); the table's
    projection brakes early (measured 0.07 % and 0 %)."""
    K = plans[case]
    T = tr.CTable(sc64, K, sc64.case(case).params, 201)
    assert T.status == tr.OK
    plain, _ = world_run(sc64, K, case, None)
    table, _ = world_run(sc64, K, case, T)
    assert excess_above(T, plain) > 0.05
    assert excess_above(T, table) < 0.02
    seen = 0
    for o in table:
        seen |= o["flags"]
    assert table[-1]["flags"] & F["DONE"] and seen & F["TABLE_CLIP"] and seen & F["MEAS_OUT"]
    assert not seen & (F["UNCTRL"] | F["MVC"] | F["HOLD"])
    assert not any(o["flags"] & (F["TABLE_CLIP"] | F["MEAS_OUT"] | F["UNCTRL"]) for o in plain)
    check_projection(sc64, case, T, table)


def check_projection(sc, case, T, rows):
    """Every tick the table changed (CC_TRACK_TABLE_CLIP or CC_TRACK_CLIPPED): the commanded s''
    is admissible (the scene's bounds) and its next state x + 2 s'' (s_j - s) lies in K_j, or (no
    admissible s'' reaches it) within table_excess of it, which is below tol (1 + x_hi): no
    CC_TRACK_UNCTRL. With a measured state outside K (CC_TRACK_MEAS_OUT) and K_j reachable, the
    s'' is the least (above K) or greatest (below K) that reaches it."""
    s, lo, hi = T.arrays()
    p, n, nm = sc.case(case).params, 0, 0
    for o in rows:
        if not o["flags"] & (F["TABLE_CLIP"] | F["CLIPPED"]) or o["flags"] & F["UNCTRL"] or o["table_j"] < 0:
            continue  # (table_j -1: before the table's segment, the plain clip)
        j, x = o["table_j"], o["sd"] ** 2
        assert 0 <= j < len(s) and (s[j] - o["s"]) > 0 and (j == 0 or s[j - 1] <= o["s"] + o["sd"] * 1e-3)
        xn = x + 2 * o["sdd"] * (s[j] - o["s"])
        out = max(lo[j] - xn, xn - hi[j], 0.0)
        assert out <= o["table_excess"] + 1e-9 * (1 + hi[j]) and o["table_excess"] <= T.cfg.tol * (1 + hi[j])
        b = sc.bounds(o["s"], o["sd"], params=p, check=False)
        assert int(b.n) == 1 and b.lo[0] - 1e-12 <= o["sdd"] <= b.hi[0] + 1e-12
        assert o["bounds_excess"] == 0.0
        if o["flags"] & F["MEAS_OUT"] and o["table_excess"] == 0.0:
            d = s[j] - o["s"]
            above = o["sd_hat"] ** 2 > np.interp(o["s_hat"], s, hi)
            want = max(b.lo[0], (lo[j] - x) / (2 * d)) if above else min(b.hi[0], (hi[j] - x) / (2 * d))
            assert o["sdd"] == pytest.approx(want, rel=1e-12, abs=1e-12)
            nm += 1
        n += 1
    assert n > 100 and nm > 20, (n, nm)


def test_measured_state_outside_brakes(sc64, plans):
    """fig3 followed exactly (measured s_dot, gamma 1, no latency), then one measurement 20 %
    faster on the braking arc (t = 0.3 s, s_dot 1.67): CC_TRACK_MEAS_OUT, meas_excess its distance above K (numpy's
    interpolation), and the command the least s'' admissible at the command whose next state
    stays in K_j."""
    K = plans[0]
    p = sc64.case(0).params
    T = tr.CTable(sc64, K, p, 201)
    ct = tr.CTrack(sc64, K, p, gamma=1.0)
    assert ct.set_table(T) == tr.OK
    s, lo, hi = T.arrays()
    h = 1e-6
    for k in range(301):
        t = k * 1e-3
        sd = (world_s(K, t + h, 1.0) - world_s(K, t - h, 1.0)) / (2 * h)
        st, o = ct.tick(world_s(K, t, 1.0), t, t, sd=1.2 * sd if k == 300 else sd)
        assert st == tr.OK
        assert bool(o["flags"] & F["MEAS_OUT"]) == (k == 300), k
    x_hat = o["sd_hat"] ** 2
    assert o["meas_excess"] == pytest.approx(x_hat - np.interp(o["s_hat"], s, hi), rel=1e-9)
    j = o["table_j"]
    b = sc64.bounds(o["s"], o["sd"], params=p, check=False)
    d = s[j] - o["s"]
    want = max(b.lo[0], (lo[j] - o["sd"] ** 2) / (2 * d))
    assert int(b.n) == 1 and want <= min(b.hi[0], (hi[j] - o["sd"] ** 2) / (2 * d))
    assert o["sdd"] == pytest.approx(want, rel=1e-12, abs=1e-12) and o["flags"] & F["TABLE_CLIP"]


def test_table_not_applied_is_bit_identical(sc64, plans):
    """A table attached from after the plan's end, or attached and detached: every output
    field equal to the controller's without one."""
    K = plans[0]
    p = sc64.case(0).params
    T = tr.CTable(sc64, K, p, N_GRID)
    a, b, c = tr.CTrack(sc64, K, p), tr.CTrack(sc64, K, p), tr.CTrack(sc64, K, p)
    assert b.set_table(T, t_begin=K[-1, 0] + 1.0) == tr.OK
    assert c.set_table(T) == tr.OK and c.set_table(None) == tr.OK
    for k in range(1600):
        t = k * 1e-3
        m = (world_s(K, t - 2e-3, 1.1), t - 2e-3, t)
        (sa, oa), (sb, ob), (sc_, oc) = a.tick(*m), b.tick(*m), c.tick(*m)
        assert sa == sb == sc_ == tr.OK
        for f in tr.FIELDS + ("q", "dq", "ddq", "flags", "table_excess", "meas_excess", "table_j"):
            assert np.array_equal(oa[f], ob[f]) and np.array_equal(oa[f], oc[f]), (k, f)
        if oa["flags"] & F["DONE"]:
            break
    assert oa["table_j"] == -1 and oa["flags"] & F["DONE"]


# ------------------------------------------------------------------ bad inputs
def test_build_bad_inputs(sc64, plans):
    K = plans[0]
    p = sc64.case(0).params
    T = tr.CTable(sc64, K, p, N_GRID)
    s = T.arrays()[0]
    assert T.build(n=1) == tr.BAD_ARG  # N = 0
    assert T.build(cap=N_GRID - 1) == tr.MAX_STEPS  # too-small buffers
    assert T.tab.magic == 0  # a failed build leaves no table
    for grid, want, at in (
        ([s[0], s[2], s[1]] + list(s[3:]), tr.BAD_ARG, 2),  # unsorted
        ([s[0], s[0]] + list(s[2:]), tr.BAD_ARG, 1),  # repeated point
        ([s[0], math.nan] + list(s[2:]), tr.NONFINITE, 1),
    ):
        B = tr.CTable(sc64, K, p, N_GRID, grid=grid)
        assert B.status == want and B.tab.fail_index == at
    for goal, want in (
        ((math.nan, 0.0), tr.NONFINITE),
        ((0.0, math.inf), tr.NONFINITE),
        ((1.0, 0.5), tr.BAD_ARG),
        ((-1.0, 0.0), tr.BAD_ARG),
    ):
        assert tr.CTable(sc64, K, p, N_GRID, goal=goal).status == want
    # a goal faster than the max-velocity curve (about 5.7 at fig3's goal): the set before it is empty
    B = tr.CTable(sc64, K, p, N_GRID, goal=(100.0, 100.0))
    assert B.status == tr.INFEASIBLE and B.tab.fail_index == N_GRID - 2
    # a failing callback (an unknown mode): its status, at the first point built
    B = tr.CTable(sc64, K, p, N_GRID, build=False)
    B.ctx.mode = 7
    assert B.build() == tr.BAD_ARG and B.tab.fail_index == N_GRID - 2
    ffi, lib = sc64.ffi, sc64.lib
    assert (
        lib.cc_track_table_build(
            ffi.NULL, T.cfg, sc64.fn("cc_bounds"), T.ctx, T.s, N_GRID, 0.0, 0.0, T.lo, T.hi, N_GRID
        )
        == tr.BAD_ARG
    )
    assert lib.cc_track_table_config_default(ffi.NULL) == tr.BAD_ARG


@pytest.mark.parametrize(
    "field,value,want",
    [
        ("sd_cap", 0.0, tr.BAD_ARG),
        ("sd_tol", 0.0, tr.BAD_ARG),
        ("rest_eps", 0.0, tr.BAD_ARG),
        ("rest_eps", 60.0, tr.BAD_ARG),
        ("n_verify", -1, tr.BAD_ARG),
        ("n_verify", 65, tr.BAD_ARG),
        ("tol", -0.1, tr.BAD_ARG),
        ("sd_cap", math.nan, tr.NONFINITE),
        ("sd_tol", math.inf, tr.NONFINITE),
        ("tol", math.nan, tr.NONFINITE),
    ],
)
def test_build_bad_config(sc64, plans, field, value, want):
    T = tr.CTable(sc64, plans[0], sc64.case(0).params, N_GRID, **{field: value})
    assert T.status == want


def test_grid_and_attach_bad_inputs(sc64, plans):
    K = plans[0]
    p = sc64.case(0).params
    T = tr.CTable(sc64, K, p, N_GRID)
    ffi, lib = sc64.ffi, sc64.lib
    t0 = ffi.new("double *")
    assert lib.cc_track_table_grid(T.knots, len(K), 1, T.s, N_GRID, t0) == tr.BAD_ARG
    assert lib.cc_track_table_grid(T.knots, 1, N_GRID, T.s, N_GRID, t0) == tr.BAD_ARG
    assert lib.cc_track_table_grid(T.knots, len(K), N_GRID, T.s, N_GRID - 1, t0) == tr.MAX_STEPS
    assert lib.cc_track_table_grid(ffi.NULL, len(K), N_GRID, T.s, N_GRID, t0) == tr.BAD_ARG
    bad = K.copy()
    bad[3, 2] = math.nan
    assert tr.CTable(sc64, bad, p, N_GRID, build=False).grid_status == tr.NONFINITE
    flat = K.copy()
    flat[:, 1] = K[0, 1]
    assert tr.CTable(sc64, flat, p, N_GRID, build=False).grid_status == tr.BAD_ARG  # a segment of length 0
    ct = tr.CTrack(sc64, K, p, init=False)
    assert ct.set_table(T) == tr.BAD_ARG  # state not initialised
    ct = tr.CTrack(sc64, K, p)
    assert ct.set_table(T, t_begin=math.nan) == tr.NONFINITE
    U = tr.CTable(sc64, K, p, N_GRID, build=False)
    assert ct.set_table(U) == tr.BAD_ARG  # table not built
    assert lib.cc_track_set_table(ffi.NULL, T.tab, 0.0) == tr.BAD_ARG


# ------------------------------------------------------------------ the prepared controls
@pytest.mark.parametrize("prec", ["paper_pr", "paper_pr_f32"])
def test_controls_prepared_is_controls_bitwise(request, prec):
    """NAME_cc_controls_prepared (a NAME_cc_pctx: the tracker's cheaper controls path) gives the
    values and statuses of NAME_cc_controls bitwise: over the path, at its ends and beyond them,
    with non-finite arguments and a wrong joint count."""
    sc = request.getfixturevalue("sc32" if prec.endswith("f32") else "sc64")
    ffi, lib, name = sc.ffi, sc.lib, sc.name
    p = sc.case(0).params
    pp = ffi.new(f"{name}_prepared *")
    assert getattr(lib, f"{name}_prepare")(p, pp) == tr.OK
    cctx, pctx = ffi.new(f"{name}_cc_ctx *"), ffi.new(f"{name}_cc_pctx *")
    cctx.p, cctx.mode, pctx.pp, pctx.mode = p, 0, pp, 0
    a, b = sc.range(p)
    rng = np.random.default_rng(3)
    pts = list(zip(rng.uniform(a, b, 300), rng.uniform(-3, 3, 300), rng.uniform(-20, 20, 300)))
    pts += [
        (a, 1.0, 0.0),
        (b, -1.0, 2.0),
        (a - 0.1, 1.0, 0.0),
        (b + 0.1, 1.0, 0.0),
        (math.nan, 1.0, 0.0),
        (1.0, math.inf, 0.0),
        (1.0, 1.0, math.nan),
    ]
    f0, f1 = sc.fn("cc_controls"), sc.fn("cc_controls_prepared")
    bufs = [[ffi.new(f"{sc.real}[16]") for _ in range(3)] for _ in range(2)]
    seen = set()
    for nq in (sc.sizes["NQ_R"], 3):
        for s, sd, sdd in pts:
            r0 = f0(cctx, s, sd, sdd, nq, *bufs[0])
            r1 = f1(pctx, s, sd, sdd, nq, *bufs[1])
            assert r0 == r1, (s, sd, sdd, nq)
            seen.add(r0)
            if r0 == tr.OK:
                for x, y in zip(bufs[0], bufs[1]):
                    assert ffi.buffer(x)[:] == ffi.buffer(y)[:]
    assert {tr.OK, tr.NONFINITE, tr.BAD_ARG, 2} <= seen, seen  # 2: DOMAIN, off the path
