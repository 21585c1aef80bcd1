"""The coupled-torque bounds with the margins (issue 24 item 3; runtime/cc_limits.c): on
scenes/paper_pr_torque.toml (the contact C on the arm, so the torque rows are an LP over the cone
edges' multipliers and s''), a friction margin (margin_delta, margin_delta_C) and least normal
forces (margin_fmin_*), with and without the force cap, against the independent LP of
tests/limits_reference.py (reference._system's margins: shrunk edges, lower bounds on the
multipliers, the extra normal's torque column J_p^T n), both modes; the margins change the
bounds (the test is not vacuous: the reference without the normal force's torque disagrees);
plans with margins plan OK and keep the reference's bounds at their knots."""

import warnings

import numpy as np
import pytest

import cload
import limits_reference as LR
import reference as R
import test_limits as TL

LOW = {"f1max": 25.0, "t2max": 4.0}  # limits that bind at most points (tests/test_limits.py)
MARGIN_SETS = (
    {"margin_delta": 0.05, "margin_fmin_A": 1.0, "margin_fmin_B": 0.5, "margin_fmin_C": 2.0},
    {"margin_delta_C": 0.1, "margin_fmin_C": 3.0, "margin_fmax": 40.0},
    {"margin_delta": 0.02, "margin_delta_A": 0.03, "margin_fmin_C": 1.0},
)


def _values(lib, case="case fig4", **over):
    return dict(dict(R.parameter_sets(TL.lib_data(lib)))[case], **over)


@pytest.mark.parametrize("k", range(len(MARGIN_SETS)))
def test_torque_bounds_with_margins_agree_with_an_independent_lp(k):
    """120 random points per margin set (60 per mode; 360 in all), fig4's parameters and low
    limits: every point agrees with the reference LP to 1e-6 (tests/test_limits.py's _agree)."""
    lib = cload.require("paper_pr_torque")
    vals = _values(lib, **LOW, **MARGIN_SETS[k])
    bad, checked = TL._compare(lib, lib.params_from(vals), vals, 60, seed=100 + k)
    assert checked >= 100, checked
    assert not bad, f"{MARGIN_SETS[k]}: {len(bad)} of {checked} disagree, e.g. {bad[:3]}"


def _grid(lib, vals):
    model = R.Model(TL.lib_data(lib), vals)
    a, b = model.s_range
    p = lib.params_from(vals)
    pts = [(s, sd) for s in np.linspace(a + 0.01, b - 0.01, 12) for sd in (0.0, 0.4, -0.5)]
    return model, p, lib.qfun(p), a, b, pts


def test_the_margins_change_the_coupled_bounds_and_are_not_refused():
    """With margin_fmin_C = 2 (C on the arm) and margin_delta = 0.05: the bounds are OK (no
    BAD_PARAM) wherever the reference has a set, differ from the margin-free bounds at most
    points, and the reference that drops the least normal force's torque (its J_p^T n column
    zeroed) disagrees with the C at most points: the torque rows model f_min."""
    lib = cload.require("paper_pr_torque")
    vals = _values(lib, **LOW, margin_fmin_C=2.0, margin_delta=0.05)
    model, p, qf, a, b, pts = _grid(lib, vals)
    p0 = lib.params_from(_values(lib, **LOW))
    orig = LR._fmin_normals
    changed = refused = wrong_ref_agrees = 0
    for s, sd in pts:
        st, civs, n = lib.bounds_raw(p, "consistent", s, sd)
        c = [tuple(x) for x in civs[: max(0, n)]] if st == lib.OK else []
        st0, civs0, n0 = lib.bounds_raw(p0, "consistent", s, sd)
        c0 = [tuple(x) for x in civs0[: max(0, n0)]] if st0 == lib.OK else []
        pp = R.path_point(model, qf, s, a, b)
        ref = R.bounds(pp, sd, "consistent").intervals
        refused += st not in (lib.OK, lib.INFEASIBLE)
        assert TL._agree(c, ref), (s, sd, c, ref)
        changed += not TL._agree(c, c0)
        LR._fmin_normals = lambda pp_, m: [(st_, 0.0 * nv) for st_, nv in orig(pp_, m)]
        try:
            wrong_ref_agrees += TL._agree(c, R.bounds(pp, sd, "consistent").intervals)
        finally:
            LR._fmin_normals = orig
    assert refused == 0, refused
    assert changed >= 0.8 * len(pts), (changed, len(pts))
    assert wrong_ref_agrees <= 0.3 * len(pts), (wrong_ref_agrees, len(pts))


PLANS = (
    ("fig4", {"margin_delta": 0.02, "margin_fmin_A": 0.5}),
    ("fig3", {"margin_fmin_C": 0.5}),
    ("fig3", {"margin_delta_C": 0.05}),
)


@pytest.mark.parametrize("case,over", PLANS)
def test_plans_with_margins_plan_ok_and_keep_the_bounds(case, over):
    """cc_plan on paper_pr_torque with margins (both modes) returns a plan, a slower one than
    without the margin where the margin only shrinks C's cone or adds a normal force at C (fig3),
    and 25 of its knots have s'' inside the reference's bounds (margins and torque rows)."""
    lib = cload.require("paper_pr_torque")
    c = lib.api.case(case)
    allp = {k: float(getattr(c.params, k)) for k in lib.param_names}
    p = lib.api.params(**{**allp, **over})
    vals = _values(lib, f"case {case}", **over)
    model = R.Model(TL.lib_data(lib), vals)
    a, b = model.s_range
    qf = lib.qfun(lib.params_from(vals))
    for mode in ("paper", "consistent"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # paper mode's warning on backward motion
            plan = lib.api.plan(c.start, c.goal, params=p, mode=mode)
            free = lib.api.plan(c.start, c.goal, params=c.params, mode=mode)
        assert plan.duration > 0 and np.isfinite(plan.duration)
        if case == "fig3":
            assert plan.duration > free.duration + 1e-6, (mode, plan.duration, free.duration)
        for k in np.linspace(1, plan.n_knots - 2, 25).astype(int):
            s, sd, sdd = float(plan.s[k]), float(plan.s_dot[k]), float(plan.s_ddot[k])
            ivs = R.bounds(R.path_point(model, qf, s, a, b), sd, mode).intervals
            tol = 1e-4 * model.sdd_bound
            assert any(lo - tol <= sdd <= hi + tol for lo, hi in ivs), (mode, k, s, sd, sdd, ivs)


def test_a_margin_that_leaves_no_plan_is_no_retreat_as_the_dynamic_program_finds():
    """fig4 on paper_pr_torque with a friction margin of 0.05 at C (paper mode): cc_plan returns
    NO_RETREAT, and the minimum-time dynamic program over the same bounds (tests/mintime_reference.py:
    the direct plan and every one-reversal plan) finds no plan either: the status is the problem's,
    not the planner's."""
    import mintime_reference as mr

    from contactgen import StatusError

    lib = cload.require("paper_pr_torque")
    c = lib.api.case("fig4")
    allp = {k: float(getattr(c.params, k)) for k in lib.param_names}
    p = lib.api.params(**{**allp, "margin_delta_C": 0.05})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(StatusError, match="NO_RETREAT"):
            lib.api.plan(c.start, c.goal, params=p, mode="paper")
    lo, s0, s1 = float(lib.api.range(p)[0]), float(np.atleast_1d(c.start)[0]), float(np.atleast_1d(c.goal)[0])
    ref = mr.min_time(mr.api_bounds(lib.api, p, "paper"), s0, s1, lo + 1e-6, 500)
    assert not np.isfinite(ref["T"]) and not np.isfinite(ref["T_direct"]), ref["T"]
    # the same reference finds the margin-free plan
    free = mr.min_time(mr.api_bounds(lib.api, c.params, "paper"), s0, s1, lo + 1e-6, 500)
    assert np.isfinite(free["T"]), free["T"]
