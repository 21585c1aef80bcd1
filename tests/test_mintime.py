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
    return (np.ones(s.shape, bool), np.full(s.shape, -TOY["A"]),
            np.where(s < TOY["s1"], TOY["A"], 0.0))


def _runup_closed_form():
    """T(r) for the rest point r < s1, from the extremal profiles:
    backward s0 -> r: the speed cannot fall while s >= s1 (no s'' > 0 there)
    nor exceed what braking over [r, s1] removes; forward r -> g: it cannot
    grow past s1.  Each piece is bang-bang, or accelerate-coast-brake when the
    zone that admits the needed sign of s'' is shorter than half the piece."""
    A, s1, s0, g = TOY["A"], TOY["s1"], TOY["s0"], TOY["g"]

    def piece(D, f):       # distance D, the accelerating/braking zone f long
        if D / 2 <= f:
            return 2 * math.sqrt(D / A)
        return 2 * math.sqrt(2 * f / A) + (D - 2 * f) / math.sqrt(2 * A * f)

    def T(r):
        return piece(s0 - r, s1 - r) + piece(g - r, s1 - r)
    o = minimize_scalar(T, bounds=(TOY["slo"], s1 - 1e-12), method="bounded",
                        options=dict(xatol=1e-12))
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
