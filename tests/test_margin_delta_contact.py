"""A friction margin per contact, margin_delta_<contact> (issue 13; docs/c-interface.md, "Margins").

* With a friction margin at one contact only (the planner's friction angle there
  alpha_c - (margin_delta + margin_delta_c), the others' alpha - margin_delta),
  the C's s'' bounds agree with the independent LP reference (tests/reference.py:
  that contact's edges of half-angle alpha_c - margin_delta - margin_delta_c,
  written from the force directions) at more than 1,000 phase points per grid,
  both modes: paper_pr fig4 with delta at C (the fingertip), uncapped and with
  margin_fmax = 100 N (the LP of runtime/cc_lp.c), fig3 with delta at A (a sliding
  contact) over a global delta and f_min, paper_rr with delta at C and a cap, and
  squeeze with delta at one finger; the float build at the fig4 grids' points.
  The margin changes the bounds at many points, and differently from the same
  delta at every contact (so the field is per contact, not the global one).
* The checks: NaN is NONFINITE; a negative margin_delta_<c>, or one that with
  margin_delta makes alpha_c negative (each alone being fine), is BAD_PARAM;
  margin_delta + margin_delta_c = alpha_c is allowed.
* With every margin_delta_<c> 0 the bounds are bitwise those of the commit before
  them (338c4a6), with and without the other margins (bench/compare_old.py).
* The pipeline: fig4 with delta 0.05 at C and a 100 N cap plans through
  simulate.plan_case (delta={"C": 0.05}), every knot admissible for the LP with
  the margins; the float build plans it too; an unknown contact is an error.
"""

import functools
import math
import sys

import numpy as np
import pytest

import cload
import reference as R
import test_bounds_vs_lp as B
from contactgen.api import api

MODES = ("paper", "consistent")
# (scene, parameter set, margins over it): a friction margin at one contact, with other margins or not
GRIDS = {
    "pr-fig4-C": ("paper_pr", "case fig4", {"margin_delta_C": 0.05}),
    "pr-fig4-C-100N": ("paper_pr", "case fig4", {"margin_delta_C": 0.05, "margin_fmax": 100.0}),
    "pr-fig3-A-mixed": ("paper_pr", "case fig3", {"margin_delta_A": 0.1, "margin_delta": 0.02, "margin_fmin_C": 0.3}),
    "rr-C-30N": ("paper_rr", "defaults", {"margin_delta_C": 0.1, "margin_fmax": 30.0}),
    "squeeze-left": ("squeeze", "defaults", {"margin_delta_left": 0.15}),
}
KEYS = [(g, m) for g in GRIDS for m in MODES]
IDS = [f"{g}-{m}" for g, m in KEYS]


def _values(key, over=None):
    return B.grid_values(GRIDS[key], over)


@functools.lru_cache(maxsize=None)
def delta_grid(key, mode):
    scene, label, mg = GRIDS[key]
    g, model = B.margin_grid(scene, label, mg, mode)
    # the reference read the per-contact margin: only that contact's is non-zero
    assert {k for k, v in model.delta_c.items() if v} == {
        k[len("margin_delta_") :] for k in mg if k.startswith("margin_delta_")
    }
    return g


@pytest.mark.parametrize("key,mode", KEYS, ids=IDS)
def test_per_contact_delta_bounds_match_lp(key, mode):
    B.assert_grid_matches_lp(delta_grid(key, mode), "a per-contact friction margin")


def _differs(lib, p, mode, r):
    st0, civs0, n0 = lib.bounds_raw(p, mode, r.s, r.sd)
    a, b = list(r.civs), list(civs0[: max(0, min(n0, lib.MAX_INTERVALS))])
    return st0 != r.status or len(a) != len(b) or any(abs(x[0] - y[0]) + abs(x[1] - y[1]) > 1e-3 for x, y in zip(a, b))


@pytest.mark.parametrize(
    "key,mode", [k for k in KEYS if k[0] != "squeeze-left"], ids=[i for i in IDS if not i.startswith("squeeze")]
)
def test_per_contact_delta_changes_the_bounds_unlike_the_global_one(key, mode):
    """The grid is not the one without the per-contact margin, nor the one with that margin at
    every contact (margin_delta). Not squeeze: its fingers squeeze without limit, s'' is bounded
    by Theta alone with any friction (tests/test_margins.py)."""
    g = delta_grid(key, mode)
    mg = GRIDS[key][2]
    dc = {k: v for k, v in mg.items() if k.startswith("margin_delta_")}
    rest = {k: v for k, v in mg.items() if k not in dc}
    p_without = g.lib.params_from(_values(key, rest))
    glob = dict(rest, margin_delta=rest.get("margin_delta", 0.0) + sum(dc.values()))
    p_global = g.lib.params_from(_values(key, glob))
    without = sum(_differs(g.lib, p_without, mode, r) for r in g.rows)
    unlike_global = sum(_differs(g.lib, p_global, mode, r) for r in g.rows)
    print(f"{key} {mode}: changed {without} of {len(g.rows)} points; differs from the global delta at {unlike_global}")
    assert without >= len(g.rows) // 10, f"{key} {mode}: the margin changed only {without} of {len(g.rows)} points"
    assert unlike_global >= len(g.rows) // 10, f"{key} {mode}: like the global delta at all but {unlike_global}"


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("key", ["pr-fig4-C", "pr-fig4-C-100N"])
def test_float_build_per_contact_delta_matches_lp(key, mode):
    B.assert_float_grid_matches_lp(
        delta_grid(key, mode), cload.require("paper_pr_f32"), "a per-contact friction margin"
    )


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32", "paper_rr", "squeeze"])
def test_per_contact_delta_parameter_checks(scene):
    lib = cload.require(scene)
    data = cload.scene_data(scene.replace("_f32", ""))
    base = dict(R.parameter_sets(data))["defaults"]
    alphas = {c["name"]: R.evaluate(c["friction"], base) for c in data["contact"]}
    s = 0.5 * sum(lib.range(lib.params_from(base))[1:])
    cases = []
    for name, a in alphas.items():
        f = f"margin_delta_{name}"
        assert f in lib.param_names
        half = 0.5 * a
        cases += [
            ({f: math.nan}, lib.NONFINITE),
            ({f: -1e-3}, lib.BAD_PARAM),
            ({f: -math.inf}, lib.NONFINITE),
            ({f: a * (1 + 1e-6)}, lib.BAD_PARAM),
            # each alone within alpha, the sum beyond it
            ({f: half, "margin_delta": half * (1 + 1e-6)}, lib.BAD_PARAM),
            # a negative per-contact margin under a larger global one (the sum >= 0) is still negative
            ({f: -0.01, "margin_delta": 0.02}, lib.BAD_PARAM),
            ({f: half, "margin_delta": half}, lib.OK),
            ({f: a}, lib.OK),
            ({f: 0.0}, lib.OK),
            ({f: half, "margin_fmax": 50.0}, lib.OK),
        ]
    problems = B.param_check_problems(lib, base, s, cases)
    assert not problems, "\n".join(problems)


def test_delta_at_C_equal_to_alpha_leaves_C_its_normal():
    """margin_delta_C = alpha: C pushes along its normal only, A and B keep their friction;
    the LP (alpha - delta_C = 0 at C alone) agrees at a few points."""
    lib = cload.require("paper_pr")
    data = cload.scene_data("paper_pr")
    values = dict(R.parameter_sets(data))["case fig4"]
    values["margin_delta_C"] = values["alpha"]
    bad, n_ok = B.coarse_against_lp(lib, values, MODES)
    assert not bad, "\n".join(bad[:10])
    assert n_ok > 20


# ---------------------------------------------------------------- against the commit before

OLD_REV = "338c4a6"  # the last commit without margin_delta_<contact>


@pytest.mark.parametrize(
    "over",
    [
        {},
        {"margin_delta": 0.05, "margin_fmin_C": 0.5, "margin_fmin_left": 0.4, "margin_fmin_right": 0.2},
        {"margin_delta": 0.03, "margin_fmin_C": 0.5, "margin_fmax": 100.0},
    ],
    ids=["zero", "delta-fmin", "delta-fmin-cap"],
)
def test_zero_per_contact_deltas_give_the_previous_bounds_bitwise(over):
    """With every margin_delta_<c> 0 (and the other margins as given) today's bounds and F_A are
    those of the generated C and runtime of OLD_REV to the bit (bench/compare_old.py; skips where git
    or the commit is missing)."""
    sys.path.insert(0, str(cload.ROOT / "bench"))
    import compare_old

    if compare_old.git_file(OLD_REV, "generated/paper_pr/paper_pr.c") is None:
        pytest.skip(f"git or commit {OLD_REV} not available")
    for name in compare_old.SCENES:
        tmp = cload.BUILD / "compare_old"
        tmp.mkdir(parents=True, exist_ok=True)
        r = compare_old.compare(name, rev=OLD_REV, npts=150, over=over, tmp=str(tmp))
        assert r is not None and r["n"] > 500
        assert not r["status"], "\n".join(r["status"][:5])
        assert r["bounds"] == 0.0 and r["cone"] == 0.0, (name, r["bounds"], r["cone"])


# ---------------------------------------------------------------- pipeline


@functools.lru_cache(maxsize=None)
def _api(name):
    if not cload.available(name):
        pytest.skip(f"no generated/{name}: run `make generate`")
    return api.load(cload.GENERATED / name, cache_dir=cload.BUILD)


def _plan_case(**kw):
    from codegen import simulate

    return simulate.plan_case(cload.ROOT / "scenes" / "paper_pr.toml", "fig4", **kw)


@pytest.mark.parametrize("mode", MODES)
def test_fig4_with_delta_at_C_and_a_cap_plans_and_every_knot_is_admissible_for_the_lp(mode):
    plan0, info0 = _plan_case(mode=mode, f_max=100.0, generated=cload.GENERATED / "paper_pr")
    plan1, info1 = _plan_case(mode=mode, f_max=100.0, delta={"C": 0.05}, generated=cload.GENERATED / "paper_pr")
    d = info1["params"]
    assert d["margin_delta_C"] == 0.05 and d["margin_delta"] == 0.0 and d["margin_fmax"] == 100.0
    assert d["margin_delta_A"] == 0.0 and d["margin_delta_B"] == 0.0
    print(f"fig4 {mode}, f_max 100 N: {info0['duration']:.4f} s, with delta 0.05 at C {info1['duration']:.4f} s")
    assert info1["status"] == 0 and info1["duration"] != info0["duration"]
    sc = _api("paper_pr")
    c = sc.case(1)
    plan = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=sc.params(**d))
    assert plan.ok and plan.duration == info1["duration"]
    assert abs(plan.s[-1] - c.goal[0]) < 1e-9 and abs(plan.s_dot[-1]) < 1e-6
    lib = cload.require("paper_pr")
    model = R.Model(cload.scene_data("paper_pr"), d)
    assert model.delta_c == {"A": 0.0, "B": 0.0, "C": 0.05} and model.fmax == 100.0
    lp_p = lib.params_from(d)
    a, b = sc.range(sc.params(**d))
    fails = B.knots_outside_lp(plan, model, lib.qfun(lp_p), a, b, mode, stride=max(1, len(plan.t) // 300))
    assert not fails, f"{len(fails)} knots outside the LP's set:\n" + "\n".join(fails[:10])
    assert np.all(np.isfinite(plan1.q_r)) and np.all(np.isfinite(plan1.q_r_ddot))


def test_fig4_with_delta_at_C_in_the_float_build():
    plans = []
    for name in ("paper_pr_f32", "paper_pr"):
        sc = _api(name)
        c = sc.case(1)
        d = dict(sc.param_dict(c.params), margin_delta_C=0.05, margin_fmax=100.0)
        plans.append(sc.plan(c.start, c.goal, dt=1e-3, mode="consistent", params=sc.params(**d)))
    a, b = plans
    assert a.ok and b.ok
    assert a.duration == pytest.approx(b.duration, rel=2e-3)
    assert np.all(np.isfinite(a.resample(1e-3).q_r_ddot))


def test_plan_case_refuses_an_unknown_contact():
    with pytest.raises(ValueError, match="no contact 'D'"):
        _plan_case(delta={"D": 0.05}, generated=cload.GENERATED / "paper_pr")


def test_simulate_command_line_takes_delta_contact(monkeypatch, capsys):
    """contactgen simulate --case fig4 --delta 0.01 --delta-contact C=0.05: the plan gets
    margin_delta 0.01 and margin_delta_C 0.05 (the rollout itself is replaced here: the
    command line's wiring only, no MuJoCo run); an unknown contact is exit status 2."""
    from codegen import simulate

    seen = {}
    real = simulate.plan_case

    def plan_case(*a, **kw):
        plan, info = real(*a, **kw)
        seen.update(info["params"])
        return plan, info

    class Done:
        passed = True

        def summary(self):
            return "(no rollout)"

    monkeypatch.setattr(simulate, "plan_case", plan_case)
    monkeypatch.setattr(simulate, "rollout", lambda *a, **kw: Done())
    args = [
        str(cload.ROOT / "scenes" / "paper_pr.toml"),
        "--case",
        "fig4",
        "--mode",
        "consistent",
        "--generated",
        str(cload.GENERATED / "paper_pr"),
        "--f-max",
        "100",
        "--delta",
        "0.01",
    ]
    assert simulate.main(args + ["--delta-contact", "C=0.05"]) == 0
    out = capsys.readouterr().out
    assert "delta 0.01, delta_C 0.05, f_max 100 N" in out, out
    assert seen["margin_delta"] == 0.01 and seen["margin_delta_C"] == 0.05
    assert seen["margin_delta_A"] == seen["margin_delta_B"] == 0.0
    assert simulate.main(args + ["--delta-contact", "D=0.05"]) == 2
    assert "no contact 'D'" in capsys.readouterr().err
    assert simulate.main(args + ["--delta-contact", "C"]) == 2
