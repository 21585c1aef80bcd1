"""The force cap margin_fmax in the generated bounds (issue 13; docs/c-interface.md, "Margins").

* With a cap f_max on every contact's normal force the C's s'' bounds (an LP in
  runtime/cc_lp.c: a dense simplex over the edges' multipliers) agree with the
  independent LP reference (tests/reference.py: the object's Newton-Euler
  equations, scipy's HiGHS, one inequality n . f_c <= f_max per contact written
  from the contact's force directions) at more than 1,000 phase points per scene,
  in both modes, for several caps, with and without the other margins; under
  the rules of tests/test_bounds_vs_lp.py. A cap below what the motion needs
  makes the set empty with the named status INFEASIBLE at many points; the cap
  changes the bounds at many points (the comparison is not the uncapped one).
* The float build (paper_pr_f32) against the same reference (float tolerance).
* margin_fmax = 0 or +inf: the uncapped bounds, bitwise (and those of the commit
  before the cap: bench/compare_old.py, tests/test_cc_cone.py); a huge finite
  cap (the LP) gives the cone code's bounds to 1e-9.
* The checks: NaN and -inf are NONFINITE, a negative cap or one below a contact's f_min is
  BAD_PARAM (check_params, range, prepare, bounds).
* cc_lp_range itself against scipy's linprog on random small LPs (feasible,
  infeasible, unbounded, redundant equalities), double and float.
* The pipeline: fig4 with a cap plans (cc_plan through the Python API), every
  knot admissible for the reference with the cap; the float build plans it too.
"""

import functools
import math

import numpy as np
import pytest
from scipy.optimize import linprog

import cload
import reference as R
import test_bounds_vs_lp as B
from contactgen.api import api

MODES = ("paper", "consistent")
# (scene, parameter set, values over it): the caps (N) and the other margins with them
GRIDS = {
    "pr-fig3-20N": ("paper_pr", "case fig3", {"margin_fmax": 20.0}),
    "pr-fig3-5N": ("paper_pr", "case fig3", {"margin_fmax": 5.0}),  # below the weight's share: mostly empty
    "pr-fig4-100N": ("paper_pr", "case fig4", {"margin_fmax": 100.0}),
    "pr-fig4-40N-margins": ("paper_pr", "case fig4", {"margin_fmax": 40.0, "margin_fmin_C": 2.0, "margin_delta": 0.05}),
    "rr-30N": ("paper_rr", "defaults", {"margin_fmax": 30.0}),
    "squeeze-12N": ("squeeze", "defaults", {"margin_fmax": 12.0}),
}
KEYS = [(g, m) for g in GRIDS for m in MODES]
IDS = [f"{g}-{m}" for g, m in KEYS]


def _values(key, capped=True):
    scene, label, over = GRIDS[key]
    v = dict(R.parameter_sets(cload.scene_data(scene)))[label]
    if capped:
        v.update(over)
    else:
        v.update({k: x for k, x in over.items() if k != "margin_fmax"})
    return v


@functools.lru_cache(maxsize=None)
def cap_grid(key, mode):
    scene = GRIDS[key][0]
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    values = _values(key)
    assert "margin_fmax" in lib.param_names
    p = lib.params_from(values)
    st, a, b = lib.range(p)
    assert st == lib.OK
    model = R.Model(data, values)
    assert model.fmax == values["margin_fmax"]
    starts = [R.evaluate(c["start"][0], values) for c in data.get("case", [])]
    rows, skipped = B._compute_rows(lib, p, model, a, b, starts, mode)
    return B.Grid(scene, f"{GRIDS[key][1]} with {GRIDS[key][2]}", mode, lib, p, values, (a, b), rows, skipped)


@pytest.mark.parametrize("key,mode", KEYS, ids=IDS)
def test_capped_bounds_match_lp(key, mode):
    B.assert_grid_matches_lp(cap_grid(key, mode), "the cap")


@pytest.mark.parametrize("key,mode", KEYS, ids=IDS)
def test_the_cap_changes_the_bounds(key, mode):
    """The capped grid is not the uncapped one; the empty sets are INFEASIBLE (the named status)."""
    g = cap_grid(key, mode)
    p0 = g.lib.params_from(_values(key, capped=False))
    changed = emptied = 0
    for r in g.rows:
        st0, civs0, n0 = g.lib.bounds_raw(p0, mode, r.s, r.sd)
        a, b = list(r.civs), list(civs0[: max(0, min(n0, g.lib.MAX_INTERVALS))])
        if st0 != r.status or len(a) != len(b) or any(abs(x[0] - y[0]) + abs(x[1] - y[1]) > 1e-3 for x, y in zip(a, b)):
            changed += 1
        if st0 == g.lib.OK and r.status == g.lib.INFEASIBLE:
            assert r.n_out == 0 and not r.ref.intervals
            emptied += 1
    print(f"{key} {mode}: the cap changed {changed} of {len(g.rows)} points, emptied {emptied}")
    assert changed >= len(g.rows) // 10, f"{key} {mode}: the cap changed only {changed} of {len(g.rows)} points"
    if key == "pr-fig3-5N":
        assert emptied >= len(g.rows) // 2


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("key", ["pr-fig3-20N", "pr-fig4-100N", "pr-fig4-40N-margins"])
def test_float_build_capped_bounds_match_lp(key, mode):
    """The float C at the double grid's phase points against its reference (the reference's path
    derivatives are finite differences of the double build's q(s): of the float one they would be
    off by 1e-2)."""
    B.assert_float_grid_matches_lp(cap_grid(key, mode), cload.require("paper_pr_f32"), "the cap")


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32", "paper_rr", "squeeze"])
def test_cap_zero_or_inf_is_the_uncapped_bounds_bitwise_and_a_huge_cap_the_same_set(scene):
    lib = cload.require(scene)
    base = dict(R.parameter_sets(cload.scene_data(scene.replace("_f32", ""))))["defaults"]
    p0 = lib.params_from(base)
    pinf = lib.params_from({**base, "margin_fmax": math.inf})
    pbig = lib.params_from({**base, "margin_fmax": 1e7})
    st, a, b = lib.range(p0)
    rng = np.random.default_rng(3)
    tol = 1e-9 if lib.real == "double" else 1e-4
    n_ok = 0
    for s in rng.uniform(a, b, 300):
        for sd in (0.0, float(rng.uniform(-3, 3))):
            for mode in MODES:
                r0, rinf, rbig = (lib.bounds_raw(p, mode, s, sd) for p in (p0, pinf, pbig))
                assert r0 == rinf, (s, sd, mode, r0, rinf)
                assert r0[0] == rbig[0] and r0[2] == rbig[2], (s, sd, mode, r0, rbig)
                for (x0, y0), (x1, y1) in zip(r0[1][: max(r0[2], 0)], rbig[1][: max(r0[2], 0)]):
                    assert abs(x0 - x1) <= tol * max(1, abs(x0)) and abs(y0 - y1) <= tol * max(1, abs(y0)), (
                        s,
                        sd,
                        mode,
                        r0,
                        rbig,
                    )
                n_ok += r0[0] == lib.OK
    assert n_ok > 300


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32", "paper_rr", "squeeze"])
def test_cap_parameter_checks(scene):
    lib = cload.require(scene)
    base = dict(R.parameter_sets(cload.scene_data(scene.replace("_f32", ""))))["defaults"]
    fmins = [f for f in lib.param_names if f.startswith("margin_fmin_")]
    s = 0.5 * sum(lib.range(lib.params_from(base))[1:])
    cases = [
        ({"margin_fmax": math.nan}, lib.NONFINITE),
        ({"margin_fmax": -1.0}, lib.BAD_PARAM),
        ({"margin_fmax": -math.inf}, lib.NONFINITE),
        ({"margin_fmax": 0.0}, lib.OK),
        ({"margin_fmax": math.inf}, lib.OK),
        ({"margin_fmax": 50.0}, lib.OK),
    ]
    cases += [({"margin_fmax": 1.0, f: 1.5}, lib.BAD_PARAM) for f in fmins]
    cases += [({"margin_fmax": 1.5, f: 1.5}, lib.OK) for f in fmins]
    cases += [({"margin_fmax": math.inf, f: 1.5}, lib.OK) for f in fmins]
    problems = B.param_check_problems(lib, base, s, cases)
    assert not problems, "\n".join(problems)
    assert lib.LP_LIMIT == 8


def test_subnormal_theta_and_caps_give_a_valid_interval():
    """Found by the fuzzer (fuzz-long): Theta, margin_delta, margin_fmin_C and
    margin_fmax all 5e-324 (subnormal), g = 0: the LP's optimum of t = s'' +
    Theta came out an ulp past 2 Theta, and the bounds said OK with lo > hi.
    Both ends are now clamped into [-Theta, Theta]: OK with lo <= hi there,
    or INFEASIBLE, over a sweep of tiny caps and Thetas."""
    lib = cload.require("paper_pr")
    base = dict(R.parameter_sets(cload.scene_data("paper_pr")))["defaults"]
    tiny = 4.9406564584124654e-324
    bad = []
    for theta in (tiny, 1e-320, 1e-300, 1.0):
        for fmax in (tiny, 1e-320, 1e-300):
            over = dict(
                d=4.0284021602407776e-87,
                h=0.0,
                g=0.0,
                bx=0.0,
                by=0.65,
                lr=-0.6,
                Theta=theta,
                margin_delta=tiny,
                margin_fmin_C=tiny,
                margin_fmax=fmax,
            )
            p = lib.params_from({**base, **over})
            for mode in (0, 1):
                for sd in (4.0401839219400281e-87, 0.0, -1e-300, 1.0):
                    st, ivs = lib.bounds(p, mode, 0.43565024362426458, sd)
                    ok = (st == lib.INFEASIBLE and not ivs) or (
                        st == lib.OK
                        and 1 <= len(ivs)
                        and all(
                            math.isfinite(lo) and math.isfinite(hi) and -theta <= lo <= hi <= theta for lo, hi in ivs
                        )
                    )
                    if st not in (lib.OK, lib.INFEASIBLE, lib.BAD_PARAM) or not (ok or st == lib.BAD_PARAM):
                        bad.append((theta, fmax, mode, sd, st, ivs))
    assert not bad, bad


def test_an_unbounded_ray_from_absurd_magnitudes_is_lp_limit_not_an_unknown_status():
    """Found by the fuzzer (fuzz-long): paper_pr with a 2.2e5 m block, alpha 0.895 and a cap
    of 1.7e308 (finite: the LP runs). The simplex's rounding found an unbounded ray although
    t = s'' + Theta <= 2 Theta bounds the variable, and the bounds returned the LP's own
    UNBOUNDED (9), which is no NAME_* status. No optimum was reached, so it is NAME_LP_LIMIT;
    over neighbouring values every status is a named one and an OK interval is in
    [-Theta, Theta]."""
    lib = cload.require("paper_pr")
    base = dict(R.parameter_sets(cload.scene_data("paper_pr")))["defaults"]
    p = lib.params_from({**base, "l": 221183.99999999997, "alpha": 0.89531249999999996, "margin_fmax": 1.7e308})
    st, ivs = lib.bounds(p, 0, 0.43565024362426458, -3.1960784313725492)
    assert st in (lib.OK, lib.INFEASIBLE, lib.LP_LIMIT), st
    bad = []
    for l in (1e4, 221184.0, 1e7):
        for fmax in (1e300, 1.7e308):
            p = lib.params_from({**base, "l": l, "alpha": 0.89531249999999996, "margin_fmax": fmax})
            for mode in (0, 1):
                for sd in (-3.1960784313725492, 0.0, 1.0):
                    st, ivs = lib.bounds(p, mode, 0.43565024362426458, sd)
                    if st not in (lib.OK, lib.INFEASIBLE, lib.LP_LIMIT, lib.DOMAIN, lib.SINGULAR) or (
                        st == lib.OK and not all(-20.0 <= lo <= hi <= 20.0 for lo, hi in ivs)
                    ):
                        bad.append((l, fmax, mode, sd, st, ivs))
    assert not bad, bad


# ---------------------------------------------------------------- cc_lp_range


def _lp_range(lib, A_eq, b_eq, A_ub, b_ub, j):
    n = A_eq.shape[1] if A_eq.size else A_ub.shape[1]
    f = lib.lib.cc_lp_range if lib.real == "double" else lib.lib.cc_lp_range_f32
    arr = lambda x: lib.ffi.new(f"{lib.real}[]", [float(v) for v in np.ravel(x)] or [0.0])  # noqa: E731
    lo, hi = lib.ffi.new(f"{lib.real} *"), lib.ffi.new(f"{lib.real} *")
    st = f(n, A_eq.shape[0], arr(A_eq), arr(b_eq), A_ub.shape[0], arr(A_ub), arr(b_ub), j, lo, hi)
    return st, lo[0], hi[0]


def _scipy_range(A_eq, b_eq, A_ub, b_ub, j):
    n = A_eq.shape[1]
    c = np.zeros(n)
    c[j] = 1.0
    kw = dict(
        A_eq=A_eq if A_eq.size else None,
        b_eq=b_eq if A_eq.size else None,
        A_ub=A_ub if A_ub.size else None,
        b_ub=b_ub if A_ub.size else None,
        bounds=[(0, None)] * n,
        method="highs",
    )
    r1 = linprog(c, **kw)
    if r1.status == 2:
        return "infeasible", None, None
    r2 = linprog(-c, **kw)
    if r2.status == 3:
        return "unbounded", r1.x[j], None
    assert r1.status == 0 and r2.status == 0
    return "ok", r1.x[j], r2.x[j]


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32"])
def test_cc_lp_range_against_scipy_on_random_lps(scene):
    lib = cload.require(scene)
    rng = np.random.default_rng(7)
    single = lib.real == "float"
    tol = 2e-3 if single else 1e-8
    seen = {"ok": 0, "infeasible": 0, "unbounded": 0}
    problems = []
    for trial in range(400):
        n = int(rng.integers(2, 10))
        meq = int(rng.integers(0, 4))
        mub = int(rng.integers(0, 6))
        A_eq = rng.normal(size=(meq, n))
        x0 = rng.uniform(0, 2, n) * (rng.random(n) < 0.7)
        b_eq = A_eq @ x0
        if meq == 3 and trial % 5 == 0:  # a redundant equality
            A_eq[2] = A_eq[0] - 0.5 * A_eq[1]
            b_eq[2] = b_eq[0] - 0.5 * b_eq[1]
        A_ub = rng.uniform(-0.3, 1.0, size=(mub, n)) * (rng.random((mub, n)) < 0.8)
        b_ub = np.maximum(A_ub @ x0, 0) + rng.uniform(0, 1, mub)
        if trial % 7 == 3 and meq > 0:  # infeasible: an equality no x >= 0 meets
            A_eq[0] = np.abs(A_eq[0])
            b_eq[0] = -1.0
        j = int(rng.integers(0, n))
        want, lo, hi = _scipy_range(A_eq, b_eq, A_ub, b_ub, j)
        st, clo, chi = _lp_range(lib, A_eq, b_eq, A_ub, b_ub, j)
        seen[want] += 1
        code = {"ok": 0, "infeasible": 1, "unbounded": 9}[want]
        if st != code:
            problems.append(f"trial {trial}: status {st}, scipy {want} ({lo}, {hi})")
        elif want == "ok" and not (abs(clo - lo) <= tol * max(1, abs(lo)) and abs(chi - hi) <= tol * max(1, abs(hi))):
            problems.append(f"trial {trial}: [{clo}, {chi}], scipy [{lo}, {hi}]")
    assert not problems, "\n".join(problems[:10])
    assert seen["ok"] > 150 and seen["infeasible"] > 20 and seen["unbounded"] > 20, seen
    # bad arguments: sizes beyond the fixed maxima, b_ub < 0
    big = np.zeros((1, 10))  # CC_LP_MAX_VARS is 9 (CC_CONE_MAX_GEN + 1)
    assert _lp_range(lib, big, np.zeros(1), np.zeros((0, big.shape[1])), np.zeros(0), 0)[0] == lib.BAD_ARG
    assert _lp_range(lib, np.ones((1, 2)), np.ones(1), np.ones((1, 2)), -np.ones(1), 0)[0] == lib.BAD_ARG


# ---------------------------------------------------------------- pipeline


@functools.lru_cache(maxsize=None)
def _api(name):
    if not cload.available(name):
        pytest.skip(f"no generated/{name}: run `make generate`")
    return api.load(cload.GENERATED / name, cache_dir=cload.BUILD)


FIG4_CAP = 200.0


@pytest.mark.parametrize("mode", MODES)
def test_fig4_with_a_cap_plans_and_every_knot_is_admissible_for_the_lp(mode):
    sc = _api("paper_pr")
    c = sc.case(1)
    d = sc.param_dict(c.params)
    p0 = sc.params(**d)
    d["margin_fmax"] = FIG4_CAP
    p1 = sc.params(**d)
    plan0 = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=p0)
    plan1 = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=p1)
    assert plan0.ok and plan1.ok, plan1
    print(f"fig4 {mode}: {plan0.duration:.6f} s uncapped, {plan1.duration:.6f} s with f_max = {FIG4_CAP} N")
    assert plan1.duration > plan0.duration * 1.001
    assert abs(plan1.s[-1] - c.goal[0]) < 1e-9 and abs(plan1.s_dot[-1]) < 1e-6
    lib = cload.require("paper_pr")
    model = R.Model(cload.scene_data("paper_pr"), d)
    assert model.fmax == FIG4_CAP
    lp_p = lib.params_from(d)
    qf = lib.qfun(lp_p)
    a, b = sc.range(p1)
    fails = B.knots_outside_lp(plan1, model, qf, a, b, mode, stride=max(1, len(plan1.t) // 300))
    assert not fails, f"{len(fails)} knots outside the LP's set with the cap:\n" + "\n".join(fails[:10])
    smp = plan1.resample(1e-3)
    assert np.all(np.isfinite(smp.q_r)) and np.all(np.isfinite(smp.q_r_ddot))


def test_fig4_with_a_cap_in_the_float_build():
    f32, f64 = _api("paper_pr_f32"), _api("paper_pr")
    plans = []
    for sc in (f32, f64):
        c = sc.case(1)
        d = sc.param_dict(c.params)
        d["margin_fmax"] = FIG4_CAP
        plans.append(sc.plan(c.start, c.goal, dt=1e-3, mode="consistent", params=sc.params(**d)))
    a, b = plans
    assert a.ok and b.ok
    assert a.duration == pytest.approx(b.duration, rel=2e-3)
    assert np.all(np.isfinite(a.resample(1e-3).q_r_ddot))
