"""Margins in the generated bounds (issue 13, item 1; docs/c-interface.md, "Margins").

* With non-zero margins (a friction margin margin_delta and a least normal
  force margin_fmin_<contact> at every fixed robot contact) the C's s''
  bounds agree with the independent LP reference (tests/reference.py: a normal
  force column with lambda_n >= f_min, friction cones of half-angle
  alpha - delta), at more than 1,000 phase points per scene, in both modes,
  under the same rules as tests/test_bounds_vs_lp.py; and the margins change
  the bounds at many of those points (the comparison is not the zero-margin one).
* The parameter checks: a delta that makes a friction angle negative, a
  negative delta or f_min is BAD_PARAM (check_params, bounds, prepare).
* The pipeline: fig3 with f_min = 0.5 N at C plans (both modes), takes longer
  than with zero margins, and every knot is admissible for the LP with the
  margins; resample and controls run on it; the float build plans it too.
  With f_min = 1 N fig3 has no plan: the push at C topples the upright block,
  so it cannot rest at the goal pi/2 (least s'' there +0.0205 in the C, and
  the LP agrees); the plan fails INFEASIBLE in its goal phase.
(Zero margins give today's bounds bitwise: tests/test_cc_cone.py and
bench/compare_old.py --rev 16b540e --tol 0 --tol-f32 0.)
"""

import functools

import numpy as np
import pytest

import cload
import reference as R
import test_bounds_vs_lp as B
from contactgen.api import api

MODES = ("paper", "consistent")
# per scene: the parameter set compared and its margins
MARGINS = {
    "paper_pr": ("case fig3", {"margin_delta": 0.08, "margin_fmin_C": 1.0}),
    "paper_rr": ("defaults", {"margin_delta": 0.05, "margin_fmin_C": 0.5}),
    "squeeze": ("defaults", {"margin_delta": 0.1, "margin_fmin_left": 0.7, "margin_fmin_right": 0.3}),
}
SCENES = [n for n, _ in cload.scenes() if n in MARGINS]
KEYS = [(n, m) for n in SCENES for m in MODES]
IDS = [f"{n}-{m}" for n, m in KEYS]


def _values(scene, margins=True):
    label, mg = MARGINS[scene]
    v = dict(R.parameter_sets(cload.scene_data(scene)))[label]
    if margins:
        v.update(mg)
    return v


@functools.lru_cache(maxsize=None)
def margin_grid(scene, mode):
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    values = _values(scene)
    assert set(MARGINS[scene][1]) <= set(R.margin_fields(data)) <= set(lib.param_names)
    p = lib.params_from(values)
    st, a, b = lib.range(p)
    assert st == lib.OK
    model = R.Model(data, values)
    starts = [R.evaluate(c["start"][0], values) for c in data.get("case", [])]
    rows, skipped = B._compute_rows(lib, p, model, a, b, starts, mode)
    return B.Grid(scene, MARGINS[scene][0] + " with margins", mode, lib, p, values, (a, b), rows, skipped)


@pytest.mark.parametrize("scene,mode", KEYS, ids=IDS)
def test_margin_bounds_match_lp(scene, mode):
    B.assert_grid_matches_lp(margin_grid(scene, mode), "margins")


@pytest.mark.parametrize("scene,mode", KEYS, ids=IDS)
def test_margins_change_the_bounds(scene, mode):
    """The margin grid is not the zero-margin one: at many points the bounds (or feasibility) differ.
    Not squeeze: its fingers squeeze without limit (internal forces), so any friction holds the
    object and s'' is limited by Theta alone, margins or not (the LP agrees, test above)."""
    if scene == "squeeze":
        pytest.skip("squeeze: s'' bounded by Theta alone at every point with any friction (internal forces)")
    g = margin_grid(scene, mode)
    p0 = g.lib.params_from(_values(scene, margins=False))
    changed = 0
    for r in g.rows:
        st0, civs0, n0 = g.lib.bounds_raw(p0, mode, r.s, r.sd)
        k0 = max(0, min(n0, g.lib.MAX_INTERVALS))
        a, b = list(r.civs), list(civs0[:k0])
        if st0 != r.status or len(a) != len(b) or any(abs(x[0] - y[0]) + abs(x[1] - y[1]) > 1e-3 for x, y in zip(a, b)):
            changed += 1
    assert changed >= len(g.rows) // 4, f"{scene} {mode}: margins changed only {changed} of {len(g.rows)} points"


@pytest.mark.parametrize("scene", SCENES)
def test_margin_parameter_checks(scene):
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    base = _values(scene, margins=False)
    alphas = [R.evaluate(c["friction"], base) for c in data["contact"]]
    fmins = [f for f in R.margin_fields(data) if f.startswith("margin_fmin_")]
    s = 0.5 * sum(lib.range(lib.params_from(base))[1:])
    bad_sets = [{"margin_delta": min(alphas) + 1e-9}, {"margin_delta": -1e-3}]
    bad_sets += [{f: -0.1} for f in fmins]
    ok_sets = [{"margin_delta": min(alphas)}, {"margin_delta": 0.0}] + [{f: 2.0} for f in fmins]
    cases = [(o, lib.BAD_PARAM) for o in bad_sets] + [(o, lib.OK) for o in ok_sets]
    problems = B.param_check_problems(lib, base, s, cases)
    assert not problems, "\n".join(problems)


def test_delta_equal_to_alpha_is_frictionless():
    """delta = alpha: the cones are the normals alone; the LP (alpha - delta = 0) agrees at a few points."""
    scene = "paper_pr"
    lib = cload.require(scene)
    values = _values(scene, margins=False)
    values["margin_delta"] = values["alpha"]
    bad, _ = B.coarse_against_lp(lib, values, MODES)
    assert not bad, "\n".join(bad[:10])


# ---------------------------------------------------------------- pipeline


@functools.lru_cache(maxsize=None)
def _api(name):
    if not cload.available(name):
        pytest.skip(f"no generated/{name}: run `make generate`")
    return api.load(cload.GENERATED / name, cache_dir=cload.BUILD)


FMIN = 0.5  # N at C: fig3's least s'' at rest at pi/2 is -0.0481 + 0.0687 f_min, so f_min < 0.70 N


def _fig3(sc, fmin=0.0, delta=0.0):
    c = sc.case(0)
    d = sc.param_dict(c.params)
    d.update({"margin_fmin_C": fmin, "margin_delta": delta})
    return c, sc.params(**d), d


@pytest.mark.parametrize("mode", MODES)
def test_fig3_with_fmin_plans_longer_and_every_knot_is_admissible_for_the_lp(mode):
    sc = _api("paper_pr")
    c, p0, _ = _fig3(sc)
    _, p1, values = _fig3(sc, fmin=FMIN)
    plan0 = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=p0)
    plan1 = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=p1)
    assert plan0.ok and plan1.ok
    print(f"fig3 {mode}: {plan0.duration:.6f} s with zero margins, {plan1.duration:.6f} s with f_min = {FMIN} N")
    assert plan1.duration > plan0.duration * 1.001
    assert abs(plan1.s[-1] - c.goal[0]) < 1e-9 and abs(plan1.s_dot[-1]) < 1e-6
    # every knot against the LP with the margins (the at-rest side as in tests/test_integrator.py)
    lib = cload.require("paper_pr")
    data = cload.scene_data("paper_pr")
    model = R.Model(data, {k: v for k, v in values.items()})
    assert model.fmin == {"C": FMIN}
    lp_p = lib.params_from(values)
    qf = lib.qfun(lp_p)
    a, b = sc.range(p1)
    fails = B.knots_outside_lp(plan1, model, qf, a, b, mode)
    n = len(plan1.t)
    assert not fails, f"{len(fails)} of {n} knots outside the LP's set with margins:\n" + "\n".join(fails[:10])
    # resample and controls: q_r integrates q_r_dot (trapezoid), finite everywhere
    smp = plan1.resample(1e-3)
    assert np.all(np.isfinite(smp.q_r)) and np.all(np.isfinite(smp.q_r_ddot))
    num = np.diff(smp.q_r, axis=0) / np.diff(smp.t)[:, None]
    mid = 0.5 * (smp.q_r_dot[1:] + smp.q_r_dot[:-1])
    assert np.max(np.abs(num - mid)) < 2e-3 * (1 + np.max(np.abs(smp.q_r_dot)))


def test_fig3_with_margins_in_the_float_build():
    f32, f64 = _api("paper_pr_f32"), _api("paper_pr")
    c32, p32, _ = _fig3(f32, fmin=FMIN)
    c64, p64, _ = _fig3(f64, fmin=FMIN)
    a = f32.plan(c32.start, c32.goal, dt=1e-3, params=p32)
    b = f64.plan(c64.start, c64.goal, dt=1e-3, params=p64)
    _, z64, _ = _fig3(f64)
    z = f64.plan(c64.start, c64.goal, dt=1e-3, params=z64)
    assert a.ok and b.ok and b.duration > z.duration
    assert a.duration == pytest.approx(b.duration, rel=1e-3)
    smp = a.resample(1e-3)
    assert np.all(np.isfinite(smp.q_r_ddot))
    s = np.linspace(0.75, 1.5, 40)
    b32, b64 = f32.bounds(s, 0.3, params=p32), f64.bounds(s, 0.3, params=p64)
    ok = (b32.n > 0) & (b64.n > 0)
    assert ok.sum() > 20 and np.all(b32.n == b64.n)
    assert np.allclose(b32.lower[ok], b64.lower[ok], rtol=1e-3, atol=1e-3)
    assert np.allclose(b32.upper[ok], b64.upper[ok], rtol=1e-3, atol=1e-3)


@pytest.mark.parametrize("mode", MODES)
def test_fig3_with_fmin_1N_cannot_rest_at_the_goal(mode):
    """f_min = 1 N at C: the C and the LP both find no s'' <= 0 at rest at pi/2 (the push
    topples the block), and the plan fails INFEASIBLE in its goal phase."""
    sc = _api("paper_pr")
    c, p1, values = _fig3(sc, fmin=1.0)
    plan = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=p1, check=False)
    assert plan.status_name == "INFEASIBLE" and plan.phase_name == "GOAL", plan
    lib = cload.require("paper_pr")
    lp_p = lib.params_from(values)
    a, b = sc.range(p1)
    model = R.Model(cload.scene_data("paper_pr"), values)
    pp = R.path_point(model, lib.qfun(lp_p), b, a, b)
    ref = R.bounds(pp, 0.0, mode)
    st, ivs = lib.bounds(lp_p, mode, b, 0.0)
    assert st == lib.OK and ivs and ref.intervals
    assert ivs[0][0] > 0.01 and B.close(ivs[0][0], ref.intervals[0][0]), (ivs, ref.intervals)


def test_simulator_takes_the_scene_physics_not_the_planner_margins():
    """codegen.simulate gets a plan's whole params dict: its margin_* fields are the planner's, ignored there."""
    from codegen.scene import scene as scene_mod
    from codegen import simulate

    sc = scene_mod.load(cload.ROOT / "scenes" / "paper_pr.toml")
    v = simulate._values(sc, {"alpha": 0.25, "margin_delta": 0.1, "margin_fmin_C": 1.0})
    assert v["alpha"] == 0.25 and not any(k.startswith("margin_") for k in v)
    with pytest.raises(ValueError):
        simulate._values(sc, {"no_such": 1.0})
