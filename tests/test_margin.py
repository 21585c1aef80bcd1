"""The planner's safety margin (cc_config.sdd_margin, sdd_margin_frac; issue 11,
item 5): cc_plan plans with every admissible interval [lo, hi] shrunk to
[lo + m, hi - m], m = sdd_margin + sdd_margin_frac (hi - lo), and an
interval narrower than 2 m dropped.

References, none of them the runtime's margin code:
- a callback that shrinks another's set itself (margin_bounds in
  tests/integrator_harness.py): the config's margin must give bitwise the
  plan of the margin-free planner on that callback;
- closed forms on toy bounds (bang-bang on a constant interval);
- the independent LP (tests/reference.py, own geometry and Newton-Euler):
  every knot and every midpoint of the paper plans lies in the LP's set
  shrunk by the margin;
- the independent minimum-time reference (tests/mintime_reference.py) on the
  shrunk bounds: no faster plan inside the shrunk set.

Run:  .venv/bin/python -m pytest -q tests/test_margin.py
"""

import math

import numpy as np
import pytest

from integrator_harness import CC_STATUS, POLICY_FIXED, POLICY_MAX, get_lib, paper_available

paper = pytest.mark.skipif(not paper_available(), reason="generated/paper_pr not present")
MODES = {"paper": 0, "consistent": 1}


@pytest.fixture(scope="module")
def L():
    return get_lib()


def _shrink(intervals, margin, frac):
    """the documented rule, in Python (for the LP's and the reference's sets)"""
    out = []
    for lo, hi in intervals:
        m = margin + frac * (hi - lo)
        if lo + m <= hi - m:
            out.append((lo + m, hi - m))
    return out


def _wrapped(L, bf, ctx, margin, frac):
    mc = L.ffi.new("margin_ctx *")
    mc.inner = bf
    mc.ictx = ctx
    mc.margin = margin
    mc.frac = frac
    return mc


def _same_plan(a, b):
    """bitwise: status, duration, switches and every knot"""
    (st1, arr1, r1, _), (st2, arr2, r2, _) = a, b
    assert st1 == st2 and r1.status == r2.status and r1.cb_status == r2.cb_status
    assert r1.duration.hex() == r2.duration.hex(), (r1.duration, r2.duration)
    assert r1.n_knots == r2.n_knots and r1.n_switch == r2.n_switch
    for i in range(r1.n_switch):
        x, y = r1.sw[i], r2.sw[i]
        assert (x.kind, x.t.hex(), x.s.hex(), x.sd.hex()) == (y.kind, y.t.hex(), y.s.hex(), y.sd.hex()), i
    if st1 == 0:
        assert arr1.tobytes() == arr2.tobytes()
    else:
        assert (r1.phase, r1.fail_s.hex(), r1.fail_sd.hex()) == (r2.phase, r2.fail_s.hex(), r2.fail_sd.hex())


# ---------------------------------------------------------------- toys
TOY_CASES = [  # (toy kind and parameters, start, goal)
    (dict(kind=0), 0.0, 2.0),  # pendulum: MVC switch points
    (dict(kind=1, static_eq=1), 0.5, 1.5),  # retreat, a point set {0} at rest
    (dict(kind=2, a0=-1.0, a1=2.0), 0.0, 1.0),  # bang-bang
    (dict(kind=3, a0=2.0, a1=1.0, s1=0.4, A=3.0), 0.0, 1.0),  # a jump of the bound
]
MARGINS = [(0.0, 0.0), (0.05, 0.0), (0.0, 0.01), (0.02, 0.005), (0.3, 0.1)]


@pytest.mark.parametrize("margin,frac", MARGINS)
@pytest.mark.parametrize("case", range(len(TOY_CASES)), ids=["pendulum", "retreat", "bang-bang", "jump"])
def test_margin_is_the_plan_on_the_shrunk_callback(L, case, margin, frac):
    """cc_config's margin gives bitwise the plan (or the failure) that the
    margin-free planner gives on a callback which shrinks the set itself; at
    zero margins that is the callback's own plan (today's plan)."""
    kw, s0, sg = TOY_CASES[case]
    p = L.toy(**kw)
    mine = L.plan(
        L.config(-2.0, 3.0, 1e-3, sdd_margin=margin, sdd_margin_frac=frac), L.lib.toy_bounds, p, s0, 0.0, sg, 0.0
    )
    ref = L.plan(
        L.config(-2.0, 3.0, 1e-3), L.lib.margin_bounds, _wrapped(L, L.lib.toy_bounds, p, margin, frac), s0, 0.0, sg, 0.0
    )
    _same_plan(mine, ref)
    if margin == 0.0 and frac == 0.0:
        _same_plan(mine, L.plan(L.config(-2.0, 3.0, 1e-3), L.lib.toy_bounds, p, s0, 0.0, sg, 0.0))
    if case != 1:  # (the retreat toy does not reach its goal with these margins)
        assert mine[0] == 0, mine[0]


@pytest.mark.parametrize("margin,frac", [(0.0, 0.0), (0.25, 0.0), (0.0, 0.1), (0.1, 0.2)])
def test_bang_bang_with_margin_is_exact(L, margin, frac):
    """constant [-1, 2] shrunk to [-1 + m, 2 - m], m = margin + 3 frac: rest
    to rest over distance 1, accelerate at A = 2 - m, brake at D = 1 - m:
    T = sqrt(2 (A + D) / (A D)), switch at s = D / (A + D)."""
    p = L.toy(2, a0=-1.0, a1=2.0)
    st, arr, res, _ = L.plan(
        L.config(-2, 3, 0.01, sdd_margin=margin, sdd_margin_frac=frac), L.lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0
    )
    assert st == 0
    m = margin + 3.0 * frac
    A, D = 2.0 - m, 1.0 - m
    assert res.sw[0].s == pytest.approx(D / (A + D), abs=1e-12)
    assert res.duration == pytest.approx(math.sqrt(2.0 * (A + D) / (A * D)), abs=1e-12)
    assert arr[:, 3].max() == pytest.approx(A, abs=1e-12) and arr[:, 3].min() == pytest.approx(-D, abs=1e-12)


def test_an_interval_narrower_than_twice_the_margin_is_dropped(L):
    """[-0.5, 0.5] with m = 0.5 is the point {0} (kept: not narrower than 2 m);
    with m a little larger it is dropped and the state is INFEASIBLE for the
    planner, reported as a callback INFEASIBLE (cb_status 1)."""
    p = L.toy(2, a0=-0.5, a1=0.5)
    for margin, frac, ok in (
        (0.5, 0.0, True),
        (0.25, 0.25 - 2.0**-10, True),
        (0.0, 0.5 - 2.0**-10, True),
        (0.5 + 2.0**-20, 0.0, False),
        (0.25, 0.25 + 2.0**-10, False),
    ):
        cfg = L.config(-2, 3, 0.01, sdd_margin=margin, sdd_margin_frac=frac)
        st, arr, res = L.integrate(
            cfg, L.lib.toy_bounds, p, 1, POLICY_FIXED, 0.0, 0.0, 0.1, stop_at_rest=0, sdd_fixed=0.0
        )
        if ok:
            assert st == 0 and arr.shape[0] > 2 and np.all(arr[:, 1] == 0.0), (margin, frac, st)
        else:
            assert st == CC_STATUS["INFEASIBLE"] and res.cb_status == 1, (margin, frac, st)
        st, _, res = L.integrate(cfg, L.lib.toy_bounds, p, 1, POLICY_MAX, 0.0, 0.0, 0.1, stop_at_rest=0)
        assert st == (0 if ok else CC_STATUS["INFEASIBLE"]), (margin, frac, st)


def test_bad_margins_are_refused_up_front(L):
    """NaN, inf, negative margins and fractions outside [0, 0.5): CC_NONFINITE for the
    non-finite ones and CC_BAD_ARG for the others, from cc_plan and cc_integrate before any
    bounds call (bad_bounds would make any call CC_CB_ERROR)."""
    nan, inf = float("nan"), float("inf")
    bad = [
        dict(sdd_margin=nan),
        dict(sdd_margin=inf),
        dict(sdd_margin=-1e-12),
        dict(sdd_margin=-inf),
        dict(sdd_margin_frac=nan),
        dict(sdd_margin_frac=-1e-12),
        dict(sdd_margin_frac=0.5),
        dict(sdd_margin_frac=0.7),
        dict(sdd_margin_frac=inf),
    ]
    for kw in bad:
        cfg = L.config(-2, 3, 0.01, **kw)
        want = CC_STATUS["BAD_ARG"] if all(math.isfinite(v) for v in kw.values()) else CC_STATUS["NONFINITE"]
        assert L.plan(cfg, L.lib.bad_bounds, L.ffi.NULL, 0.0, 0.0, 1.0, 0.0)[0] == want, kw
        st, _, _ = L.integrate(cfg, L.lib.bad_bounds, L.ffi.NULL, 1, POLICY_MAX, 0.0, 0.0, 1.0)
        assert st == want, kw
    for kw in (
        dict(sdd_margin=0.0),
        dict(sdd_margin=-0.0),
        dict(sdd_margin_frac=0.5 - 2.0**-53),
        dict(sdd_margin=1e300),
    ):
        cfg = L.config(-2, 3, 0.01, **kw)  # accepted: the callback is called (and refused)
        assert L.plan(cfg, L.lib.bad_bounds, L.ffi.NULL, 0.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["CB_ERROR"], kw


# ---------------------------------------------------------------- paper scene
def _paper(L, case, mode, **kw):
    c = L.paper_case(case, MODES[mode])
    cfg = L.config(c["s_min"], c["s_max"], 1e-3, **kw)
    st, arr, res, traj = L.plan(
        cfg, L.lib.pp_bounds, c["ctx"], c["start"][0], c["start"][1], c["goal"][0], c["goal"][1]
    )
    return c, st, arr, res, traj


@paper
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", list(MODES))
def test_paper_margin_is_the_plan_on_the_shrunk_callback(L, case, mode):
    margin, frac = (0.01, 2e-4) if case == 0 else (0.3, 0.01)
    c = L.paper_case(case, MODES[mode])
    args = (c["start"][0], c["start"][1], c["goal"][0], c["goal"][1])
    mine = L.plan(
        L.config(c["s_min"], c["s_max"], 1e-3, sdd_margin=margin, sdd_margin_frac=frac),
        L.lib.pp_bounds,
        c["ctx"],
        *args,
    )
    ref = L.plan(
        L.config(c["s_min"], c["s_max"], 1e-3),
        L.lib.margin_bounds,
        _wrapped(L, L.lib.pp_bounds, c["ctx"], margin, frac),
        *args,
    )
    assert mine[0] == 0
    _same_plan(mine, ref)


# Margins for which the plan exists: fig3 must brake into its goal (theta =
# pi/2, at rest) with the least s'' near -0.048, so a margin of 0.05 leaves
# no braking there (CC_INFEASIBLE, goal curve); fig4's bounds are +-20 wide.
SMOOTH = {
    0: dict(sdd_margin=[1e-4, 2e-4, 4e-4, 8e-4, 1.6e-3], sdd_margin_frac=[2.5e-6, 5e-6, 1e-5, 2e-5, 4e-5]),
    1: dict(sdd_margin=[0.01, 0.02, 0.04, 0.08, 0.16], sdd_margin_frac=[5e-4, 1e-3, 2e-3, 4e-3, 8e-3]),
}


@paper
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", list(MODES))
def test_duration_grows_smoothly_with_the_margin(L, case, mode):
    """T(m) increases strictly with each kind of margin, and for small
    margins it is nearly linear: the secant slope (T(m) - T(0)) / m varies by
    less than 10 % over a factor of 16 in m (measured: 5.4 % at most, fig4
    consistent, frac; 1.6 % fig3), and smoothly: it is itself linear in m
    (T quadratic) within 0.5 %.  The structure (switch kinds) does not
    change."""
    _, st, _, res0, _ = _paper(L, case, mode)
    assert st == 0
    kinds0 = [res0.sw[i].kind for i in range(res0.n_switch)]
    for key, ms in SMOOTH[case].items():
        Ts = []
        for m in ms:
            _, st, _, res, _ = _paper(L, case, mode, **{key: m})
            assert st == 0, (key, m, st)
            assert [res.sw[i].kind for i in range(res.n_switch)] == kinds0, (key, m)
            Ts.append(res.duration)
        Ts = np.array(Ts)
        assert np.all(np.diff(np.concatenate([[res0.duration], Ts])) > 0), (key, Ts)
        slopes = (Ts - res0.duration) / np.array(ms)
        print(case, mode, key, "dT/dm:", slopes)
        assert slopes.max() < 1.1 * slopes.min(), (key, slopes)  # first order dominates
        fit = np.polyval(np.polyfit(ms, slopes, 1), ms)
        assert np.abs(fit - slopes).max() < 5e-3 * slopes.min(), (key, slopes)  # no kink, no jump


def _lp_points(L, traj, n, every):
    """the plan's knots (every `every`-th, and every knot that is part of a
    pair) and the midpoint of each knot interval after them, as (t, s, sd,
    sdd, left): left marks the first knot of a pair (a left limit of s'',
    checked at the state 1e-7 s before it)"""
    kn = [(traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd) for i in range(n)]
    out = L.ffi.new("cc_knot *")
    pts = []
    for i in range(n):
        pair_first = i + 1 < n and kn[i + 1][0] == kn[i][0]
        pair_second = i > 0 and kn[i - 1][0] == kn[i][0]
        if i % every and not pair_first and not pair_second:
            continue
        if pair_first and i > 0:
            assert L.lib.cc_eval(traj, n, kn[i][0] - 1e-7, out) == 0
            pts.append((out.t, out.s, out.sd, kn[i][3], True))
        else:
            pts.append(kn[i] + (False,))
        if i + 1 < n and kn[i + 1][0] > kn[i][0]:
            assert L.lib.cc_eval(traj, n, 0.5 * (kn[i][0] + kn[i + 1][0]), out) == 0
            pts.append((out.t, out.s, out.sd, out.sdd, False))
    return pts


def _lp_set(R, model, qf, a, b, s, sd, mode):
    """the LP's admissible intervals at (s, sd); HiGHS now and then calls
    one of these bounded LPs unbounded (a near-zero right-hand side), and
    then the set 1e-9 further along s is taken (it moves by O(1e-9), far
    below the tolerance)"""
    for ds in (0.0, 1e-9, -1e-9):
        pp = R.path_point(model, qf, min(max(s + ds, a), b), a, b)
        try:
            return R.bounds(pp, sd, mode).intervals
        except R.ReferenceLPError:
            print("LP reference failed at s=%r sd=%r (ds %g)" % (s, sd, ds))
    raise AssertionError("LP reference failed near s=%r sd=%r" % (s, sd))


def _lp_outside(L, case, mode, traj, n, margin, frac, every, tol):
    """points of the plan whose s'' is not in the LP reference's set shrunk
    by (margin, frac), within tol"""
    from test_integrator import _lp_context

    R, model, qf, a, b = _lp_context(mode, case)
    out = L.ffi.new("cc_knot *")
    T = traj[n - 1].t
    bad = []
    pts = _lp_points(L, traj, n, every)
    for t_, s, sd, sdd, left in pts:
        if sd == 0.0:  # at rest: the side the plan arrives from / leaves to
            tn = t_ + 1e-6 if t_ + 1e-6 <= T else t_ - 1e-6
            assert L.lib.cc_eval(traj, n, tn, out) == 0
            sd = math.copysign(1e-12, out.sd)
        ivs = _shrink(_lp_set(R, model, qf, a, b, s, sd, mode), margin, frac)
        if not any(lo - tol <= sdd <= hi + tol for lo, hi in ivs):
            bad.append("t=%.6f s=%.6f s_dot=%.6f s''=%.5f: shrunk LP set %s" % (t_, s, sd, sdd, ivs))
    return bad, len(pts)


LP_MARGINS = {0: [(0.02, 0.0), (0.0, 5e-4)], 1: [(0.5, 0.0), (0.0, 0.02)]}
TOL = 2e-3  # s'' (rad/s^2), as the margin-free LP recheck: far below these margins


def _lp_check(L, case, mode, margin, frac, every):
    c, st, arr, res, traj = _paper(L, case, mode, sdd_margin=margin, sdd_margin_frac=frac)
    assert st == 0
    bad, npts = _lp_outside(L, case, mode, traj, res.n_knots, margin, frac, every, TOL)
    assert not bad, "%d of %d points outside the shrunk set:\n" % (len(bad), npts) + "\n".join(bad[:10])
    return c


@paper
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", list(MODES))
def test_plan_stays_inside_the_shrunk_lp_set(L, case, mode):
    """every 25th knot, every knot of a pair (switches, jumps) and the
    midpoints after them lie in the independent LP's set shrunk by the
    margin (one absolute, one relative margin per case and mode); and the
    check can fail: the margin-free plan leaves the shrunk set."""
    for margin, frac in LP_MARGINS[case]:
        _lp_check(L, case, mode, margin, frac, every=25)
    _, st, arr, res, traj = _paper(L, case, mode)
    bad, npts = _lp_outside(L, case, mode, traj, res.n_knots, *LP_MARGINS[case][0], every=100, tol=TOL)
    assert len(bad) > npts // 4, (len(bad), npts)


@paper
@pytest.mark.slow
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", list(MODES))
def test_plan_stays_inside_the_shrunk_lp_set_every_knot(L, case, mode):
    """every knot and every midpoint, both margins"""
    for margin, frac in LP_MARGINS[case]:
        _lp_check(L, case, mode, margin, frac, every=1)


@paper
@pytest.mark.parametrize("mode", list(MODES))
def test_no_faster_plan_inside_the_shrunk_set(mode):
    """fig4 with a margin: cc_plan's duration equals the independent
    minimum-time reference's on the shrunk bounds (grid of 2000 intervals,
    every rest point) to 0.1 %, and the reference finds no faster plan."""
    import cload
    import mintime_reference as mr
    from ccplan_scene import ScenePlanner

    sc = cload.require("paper_pr")
    st, p, start, goal = sc.case(1)
    st, smin, smax = sc.range(p)
    for margin, frac in LP_MARGINS[1]:
        st, res, _ = ScenePlanner("paper_pr").plan(
            p, mode, start[0], goal[0], dt=1e-3, sdd_margin=margin, sdd_margin_frac=frac
        )
        assert st == 0
        B = mr.SceneBounds("paper_pr", p, mode)

        def shrunk(s, sd, B=B, margin=margin, frac=frac):
            ok, lo, hi = B(s, sd)
            m = margin + frac * (hi - lo)
            return ok & (lo + m <= hi - m), lo + m, hi - m

        r = mr.min_time(shrunk, start[0], goal[0], smin + 1e-6, 2000)
        print(mode, margin, frac, "cc_plan %.6f s, reference %.6f s" % (res.duration, r["T"]))
        assert r["T"] == pytest.approx(res.duration, rel=1e-3)
        assert r["T"] >= res.duration * (1 - 1e-3)


# ---------------------------------------------------------------- float build
FLOAT_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "cc_phase.h"
#include "SCENE.h"
static cc_knot traj[20000], work[40000];
int main(int argc, char **argv)
{
    SCENE_params p; SCENE_cc_ctx ctx; cc_real a[2], b[2], s0, s1; cc_config cfg; cc_result res;
    int st;
    if (argc != 5) return 2;
    st = SCENE_case(atoi(argv[1]), &p, a, b);
    if (st == 0) st = SCENE_range(&p, &s0, &s1);
    if (st == 0) st = cc_config_default(&cfg, s0, s1, (cc_real)1e-3);
    cfg.sdd_margin = (cc_real)atof(argv[3]);
    cfg.sdd_margin_frac = (cc_real)atof(argv[4]);
    ctx.p = &p; ctx.mode = atoi(argv[2]);
    if (st == 0) st = cc_plan(&cfg, SCENE_cc_bounds, &ctx, a[0], a[1], b[0], b[1], traj, 20000, work, 40000, &res);
    printf("%d %.9g\n", st, st == 0 ? (double)res.duration : 0.0);
    return 0;
}
"""


@paper
def test_float_build_plans_with_a_margin(tmp_path):
    """the float runtime (-DCC_SINGLE, generated/paper_pr_f32) plans fig3 and
    fig4 with margins, and its durations agree with the double build's to
    1e-4 relative (measured 1.5e-5 at most; tests/test_embedded.py compares
    the margin-free plans under its error model)"""
    import os
    import subprocess
    from integrator_harness import ROOT, RUNTIME, RUNTIME_SRCS

    exes = {}
    for scene, single in (("paper_pr", False), ("paper_pr_f32", True)):
        d = os.path.join(ROOT, "generated", scene)
        if not os.path.exists(os.path.join(d, scene + ".c")):
            pytest.skip("generated/%s not present" % scene)
        src = tmp_path / ("drv_%s.c" % scene)
        src.write_text(FLOAT_DRIVER.replace("SCENE", scene))
        exe = tmp_path / ("drv_" + scene)
        flags = ["-DCC_SINGLE", "-Wdouble-promotion", "-Wfloat-conversion", "-Wconversion"] if single else []
        r = subprocess.run(
            ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror"]
            + flags
            + ["-I", RUNTIME, "-I", d, str(src)]
            + RUNTIME_SRCS
            + [os.path.join(d, scene + ".c"), "-lm", "-o", str(exe)],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, r.stderr
        exes[single] = str(exe)
    for case, mode, margin, frac in (
        (0, 0, 0.01, 0.0),
        (0, 1, 0.0, 2e-4),
        (1, 0, 0.5, 0.0),
        (1, 1, 0.0, 0.02),
        (1, 1, 0.5, 0.0),
    ):
        out = {}
        for single, exe in exes.items():
            r = subprocess.run(
                [exe, str(case), str(mode), repr(margin), repr(frac)], capture_output=True, text=True, timeout=120
            )
            st, T = r.stdout.split()
            out[single] = (int(st), float(T))
        print(case, mode, margin, frac, out)
        assert out[True][0] == 0 and out[False][0] == 0, (case, mode, out)
        assert out[True][1] == pytest.approx(out[False][1], rel=1e-4), (case, mode, margin, frac, out)
