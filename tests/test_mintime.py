"""Tests of the independent minimum-time reference (tests/mintime_reference.py)
on bounds whose minimum time is known in closed form, and of its bounds
tables against the generated C.

Run:  .venv/bin/python -m pytest -q tests/test_mintime.py
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import cload
import mintime_reference as mr


def _const(A):
    def bounds(s, sd):
        s = np.asarray(s, float)
        return np.ones(s.shape, bool), np.full(s.shape, -A), np.full(s.shape, A)

    return bounds


# A toy that needs a run-up: forward acceleration (s'' > 0) is admissible
# only for s < s1, braking (s'' = -A) and coasting everywhere.  From rest
# at s0 > s1 nothing moves the object forward: it must move back past s1,
# stop there and come forward again.
TOY = dict(A=2.0, s1=0.0, s0=0.5, g=2.0, slo=-3.0)


def _runup_bounds(s, sd):
    s = np.asarray(s, float)
    return (np.ones(s.shape, bool), np.full(s.shape, -TOY["A"]), np.where(s < TOY["s1"], TOY["A"], 0.0))


def _runup_closed_form():
    """T(r) for the rest point r < s1, from the extremal profiles:
    backward s0 -> r: the speed cannot fall while s >= s1 (no s'' > 0 there)
    nor exceed what braking over [r, s1] removes; forward r -> g: it cannot
    grow past s1.  Each piece is bang-bang, or accelerate-coast-brake when the
    zone that admits the needed sign of s'' is shorter than half the piece."""
    A, s1, s0, g = TOY["A"], TOY["s1"], TOY["s0"], TOY["g"]

    def piece(D, f):  # distance D, the accelerating/braking zone f long
        if D / 2 <= f:
            return 2 * math.sqrt(D / A)
        return 2 * math.sqrt(2 * f / A) + (D - 2 * f) / math.sqrt(2 * A * f)

    def T(r):
        return piece(s0 - r, s1 - r) + piece(g - r, s1 - r)

    o = minimize_scalar(T, bounds=(TOY["slo"], s1 - 1e-12), method="bounded", options=dict(xatol=1e-12))
    return o.x, o.fun


def test_double_integrator_is_exact():
    """|s''| <= A, rest to rest over D: T = 2 sqrt(D / A).  With u constant
    on grid intervals and the switch on a grid point the discrete optimum is
    the exact one, and no retreat is faster."""
    A, s0, g = 3.0, 0.2, 1.7
    r = mr.min_time(_const(A), s0, g, -1.0, 200)
    assert r["T"] == pytest.approx(2 * math.sqrt((g - s0) / A), rel=1e-9), r["T"]
    assert r["r"] == s0 and r["T_direct"] == r["T"]
    # every retreat is slower
    assert np.all(r["T_r"][r["r_grid"] < s0] > r["T"] + 1e-3)


def test_runup_toy_converges_to_closed_form():
    """The reference's optimum over rest points converges to the closed form
    T* = sqrt(15) s at r* = -5/12 (first order: the jump of the bound at s1
    is located to one grid interval); the direct plan does not exist."""
    r_star, T_star = _runup_closed_form()
    assert T_star == pytest.approx(math.sqrt(15), rel=1e-9)
    assert r_star == pytest.approx(-5 / 12, abs=1e-6)
    errs = []
    for n in (500, 1000, 4000):
        r = mr.min_time(_runup_bounds, TOY["s0"], TOY["g"], TOY["slo"], n)
        assert math.isinf(r["T_direct"])
        assert r["r"] == pytest.approx(r_star, abs=4 * r["ds"]), (n, r["r"])
        errs.append(abs(r["T"] - T_star))
    assert errs[-1] < 1e-4 * T_star and errs[-1] < errs[0], errs


def test_runup_toy_other_rest_points_are_slower():
    """T(r) from the reference follows the closed form over the whole range
    of rest points (not only at the optimum).  With the jump s1 on the grid
    (n = 2100) u is constant on every grid interval of the exact optimum, so
    the discrete durations are exact up to the pieces whose bang-bang switch
    (the midpoint) falls between grid points (2e-8 relative)."""
    r_star, T_star = _runup_closed_form()
    A, s1, s0, g = TOY["A"], TOY["s1"], TOY["s0"], TOY["g"]
    r = mr.min_time(_runup_bounds, s0, g, TOY["slo"], 2100, coarse=1)
    rs, Ts = r["r_grid"], r["T_r"]
    sel = rs < s1 - 1e-9

    def piece(D, f):
        return 2 * math.sqrt(D / A) if D / 2 <= f else 2 * math.sqrt(2 * f / A) + (D - 2 * f) / math.sqrt(2 * A * f)

    exact = np.array([piece(s0 - x, s1 - x) + piece(g - x, s1 - x) for x in rs[sel]])
    assert sel.sum() > 2000 and np.max(np.abs(Ts[sel] - exact) / exact) < 1e-7
    # no rest point in [s1, s0] works (no forward start, no braking there)
    assert np.all(np.isinf(Ts[rs >= s1 + 1e-3]))


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_batch_bounds_match_the_scene(mode):
    """The reference's batched bounds are the generated NAME_bounds."""
    sc = cload.require("paper_pr")
    st, p, start, goal = sc.case(1)
    B = mr.SceneBounds("paper_pr", p, mode)
    rng = np.random.default_rng(3)
    s = rng.uniform(0.5, 1.57, 200)
    sd = rng.uniform(-3, 3, 200)
    ok, lo, hi = B(s, sd)
    for i in range(s.size):
        st, iv = sc.bounds(p, mode, s[i], sd[i])
        assert ok[i] == (st == 0)
        if st == 0:
            assert (lo[i], hi[i]) == (iv[0][0], iv[-1][1])


def test_tables_are_exact_in_w_or_conservative():
    """At fixed s the ends of the set are piecewise linear in w = s_dot^2
    (hi concave, lo convex); with nodes at the kinks the tables interpolate
    them exactly, and where two kinks share a table interval the chord lies
    inside the set (never admits an s'' the C does not).  Checked against the
    generated bounds at random speeds (fig4, consistent mode, both directions
    of motion)."""
    sc = cload.require("paper_pr")
    st, p, start, goal = sc.case(1)
    B = mr.SceneBounds("paper_pr", p, "consistent")
    ys = np.linspace(0.5, 1.55, 40)
    rng = np.random.default_rng(5)
    for sign in (1.0, -1.0):
        tab = mr.tables(B, ys, sign, sd_cap=10.0)
        errs = []
        for k in range(ys.size):
            if not tab["good"][k]:
                continue
            w = rng.uniform(0, tab["wmvc"][k], 30)
            ok, lo, hi = B(np.full(30, ys[k]), sign * np.maximum(np.sqrt(w), mr.REST_EPS))
            assert ok.all()
            eh = hi - np.interp(w, tab["W"][k], tab["HI"][k])
            el = np.interp(w, tab["W"][k], tab["LO"][k]) - lo
            assert eh.min() > -1e-9 and el.min() > -1e-9, (sign, k)
            errs += list(eh) + list(el)
        errs = np.array(errs)
        assert np.median(errs) < 1e-9 and errs.max() < 1e-3, (sign, np.median(errs), errs.max())


# ------------------------------------------------- cc_plan against the reference
# Cases that need a retreat (no forward start, or the direct plan stalls):
# (id, scene, case, mode, parameter overrides (h in units of l), start angle).
RETREAT_CASES = [
    ("fig4-paper", "paper_pr", 1, "paper", {}, None),
    ("fig4-consistent", "paper_pr", 1, "consistent", {}, None),
    ("h0.9-from1.0-paper", "paper_pr", 1, "paper", {"h": 0.9}, 1.0),
    ("h0.9-from1.0-consistent", "paper_pr", 1, "consistent", {"h": 0.9}, 1.0),
    ("from0.85-consistent", "paper_pr", 1, "consistent", {}, 0.85),
    ("Theta15-paper", "paper_pr", 1, "paper", {"Theta": 15.0}, None),
    ("Theta30-consistent", "paper_pr", 1, "consistent", {"Theta": 30.0}, None),
    ("rr-arm-fig4-paper", "paper_rr", 1, "paper", {}, None),
    ("rr-arm-fig4-consistent", "paper_rr", 1, "consistent", {}, None),
]
FAST = {"fig4-paper", "fig4-consistent", "h0.9-from1.0-paper", "rr-arm-fig4-paper", "from0.85-consistent"}
REL = 1e-3  # the 0.1 %; the reference at n = 2000 is within 7e-4 (it converges from below)


def _case(scene, ci, overrides, s0):
    sc = cload.require(scene)
    st, p, start, goal = sc.case(ci)
    assert st == 0
    for k, v in overrides.items():
        setattr(p, k, v * p.l if k == "h" else v)
    st, smin, smax = sc.range(p)
    return sc, p, (start[0] if s0 is None else s0), goal[0], smin


@pytest.mark.parametrize(
    "cid,scene,ci,mode,ov,s0",
    [pytest.param(*c, marks=() if c[0] in FAST else pytest.mark.slow, id=c[0]) for c in RETREAT_CASES],
)
def test_cc_plan_is_the_reference_optimum(cid, scene, ci, mode, ov, s0):
    """cc_plan (dt = 1 ms, default settings: the fastest of the direct plan
    and every retreat) against the independent minimum-time reference (grid
    of 2000 intervals over [start, goal], every rest point on that grid): the
    direct plan does not exist, the durations agree to 0.1 % and the rest
    points to 5 mrad (T is flat at its minimum), and the reference finds no
    plan faster than cc_plan's by more than that."""
    from ccplan_scene import ScenePlanner

    sc, p, s_start, s_goal, smin = _case(scene, ci, ov, s0)
    st, res, arr = ScenePlanner(scene).plan(p, mode, s_start, s_goal, dt=1e-3)
    assert st == 0, (cid, st)
    assert res.direct_status != 0 and res.sw[0].kind == 4 and res.sw[1].kind == 5  # brake, rest
    r = mr.min_time(mr.SceneBounds(scene, p, mode), s_start, s_goal, smin + 1e-6, 2000)
    assert math.isinf(r["T_direct"])
    print(
        "%s: cc_plan %.6f s (rest at %.5f), reference %.6f s (rest at %.5f)"
        % (cid, res.duration, res.sw[1].s, r["T"], r["r"])
    )
    assert r["T"] == pytest.approx(res.duration, rel=REL), (cid, res.duration, r["T"])
    assert r["T"] >= res.duration * (1 - REL)  # no faster plan
    assert abs(res.sw[1].s - r["r"]) < 5e-3, (cid, res.sw[1].s, r["r"])


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_reference_converges_to_cc_plan(mode):
    """On finer grids (2000, 4000, 8000 intervals) the reference's fig4 optimum
    approaches cc_plan's from below: within 1e-4 relative at 8000 (measured
    6.6e-5 paper, 9.3e-5 consistent), the stated error of the reference."""
    from ccplan_scene import ScenePlanner

    sc, p, s_start, s_goal, smin = _case("paper_pr", 1, {}, None)
    st, res, arr = ScenePlanner("paper_pr").plan(p, mode, s_start, s_goal, dt=1e-3)
    B = mr.SceneBounds("paper_pr", p, mode)
    gaps = []
    for n in (2000, 4000, 8000):
        r = mr.min_time(B, s_start, s_goal, smin + 1e-6, n)
        gaps.append((res.duration - r["T"]) / res.duration)
    print(mode, "relative gaps cc_plan - reference:", gaps)
    assert all(g > -1e-6 for g in gaps) and gaps[-1] < gaps[0] and gaps[-1] < 1e-4, gaps


def test_fig3_no_retreat_is_faster():
    """fig3 (h = 0.3 l from 0.7): cc_plan searches the retreats too (a backward
    start is admissible there) and returns the direct plan; in the reference
    every rest point below the start is slower than going directly."""
    from ccplan_scene import ScenePlanner

    sc, p, s_start, s_goal, smin = _case("paper_pr", 0, {}, None)
    for mode in ("paper", "consistent"):
        st, res, arr = ScenePlanner("paper_pr").plan(p, mode, s_start, s_goal, dt=1e-3)
        assert st == 0 and res.direct_status == 0 and res.n_switch == 1 and res.retreat_candidates > 0
        assert np.all(arr[:, 2] >= 0)
    r = mr.min_time(mr.SceneBounds("paper_pr", p, "paper"), s_start, s_goal, smin + 1e-6, 1000)
    assert r["r"] == s_start and r["T"] == r["T_direct"]
    back = r["r_grid"] < s_start
    assert np.all(r["T_r"][back] > r["T_direct"]), r["T_r"][back].min()


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_fig4_durations_converge_in_dt(mode):
    """cc_plan's fig4 duration at dt = 2, 1, 0.5, 0.25, 0.125 ms: the spread is
    far inside the issue's 0.05 % (measured 8e-9 relative in paper mode and
    4.2e-7 in consistent mode, where the 2 ms plan is the outlier), the
    successive differences fall to the ~4e-11 s floor by 0.25 ms, and the
    switch points (brake and rest) agree to 2e-5 (the minimum is flat in the
    brake time, so they are determined less sharply than the duration).
    Before the kink cuts (CC_PHASE_KINKS=0): 4e-7 relative and spreads up to
    2.7e-4 rad, the successive differences falling at order about 2."""
    from ccplan_scene import ScenePlanner

    sc, p, s_start, s_goal, smin = _case("paper_pr", 1, {}, None)
    P = ScenePlanner("paper_pr")
    rows = []
    for dt in (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4):
        st, res, arr = P.plan(p, mode, s_start, s_goal, dt=dt)
        assert st == 0, dt
        rows.append((dt, res.duration, res.sw[0].t, res.sw[0].s, res.sw[1].s, res.sw[res.n_switch - 1].s))
    R = np.array(rows)
    d = np.abs(np.diff(R[:, 1]))
    print(mode, "durations", R[:, 1], "successive differences", d)
    print(mode, "brake t, brake s, rest s, goal-switch s spreads", np.ptp(R[:, 2:], axis=0))
    assert np.ptp(R[:, 1]) / R[-1, 1] < 1e-6, R[:, 1]
    assert np.all(d[2:] < 1e-9), d
    assert np.all(np.ptp(R[:, 2:], axis=0) < 1e-4), R


def test_retreat_settings():
    """CC_RETREAT_NEVER (0): fig4 has no plan (no forward start); IF_STUCK
    (1): fig3 is the direct plan with no retreat tried, fig4 the same plan as
    with the default ALWAYS (2), whose fig3 plan is the direct one too."""
    from ccplan_scene import ScenePlanner

    P = ScenePlanner("paper_pr")
    for ci in (0, 1):
        sc, p, s_start, s_goal, smin = _case("paper_pr", ci, {}, None)
        for mode in ("paper", "consistent"):
            got = {}
            for ar in (0, 1, 2):
                st, res, arr = P.plan(p, mode, s_start, s_goal, dt=2e-3, allow_retreat=ar)
                got[ar] = (
                    st,
                    res.duration,
                    [(res.sw[i].kind, res.sw[i].t) for i in range(res.n_switch)],
                    res.retreat_candidates,
                )
            if ci == 0:
                assert got[0][:3] == got[1][:3] == got[2][:3] and got[1][3] == 0 and got[2][3] > 0, got
            else:
                assert got[0][0] == 9 and got[1][:3] == got[2][:3] and got[1][0] == 0, got  # CC_STUCK
