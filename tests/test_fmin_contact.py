"""A least normal force at every contact, the environment's too: margin_fmin_<contact>
(issue 13; docs/c-interface.md, "Margins").

Measured in MuJoCo (docs/simulation.md, "Keeping the environment's contacts
loaded"): fig4's time-optimal coast rides the floor's (B) and then the apex's (A)
normal force down to zero, so the block leaves them at the slightest lag.  A
least normal force at A and B keeps them loaded.  At a sliding contact the force
is on one friction edge e, so its normal force is at least f_min when that edge's
multiplier is at least f_min / (n . e) (runtime/cc_cone.c, cc_cone_slide_fmin);
where the contact sticks (consistent mode at rest, s'' = 0) the force is f_min n
plus its cone, as at a fixed contact.

* The C's s'' bounds agree with the independent LP reference (tests/reference.py:
  the edge multiplier's lower bound f_min / (n . e) written from the force
  directions, or the extra normal force where both edges are used) at more than
  1,000 phase points per grid, both modes: paper_pr fig4 with f_min at A and B,
  without and with a 100 N cap and a friction margin at C (the LP of
  runtime/cc_lp.c), fig3 with f_min at B alone, paper_rr with f_min at A; the
  float build at the fig4 grids' points.
* The margin changes the bounds at many points, and differently from a pure
  normal shift f_min n at a sliding contact (the fixed contacts' form, which
  would let a sliding contact's friction fall below the Coulomb force).
* The checks: NaN is NONFINITE, a negative f_min or one above margin_fmax BAD_PARAM.
* The pipeline: fig4 with f_min 3 N at A and B plans through simulate.plan_case
  (f_min={"A": 3, "B": 3}), every knot admissible for the LP with the margins.
"""

import functools
import math

import numpy as np
import pytest

import cload
import reference as R
import test_bounds_vs_lp as B

MODES = ("paper", "consistent")
GRIDS = {
    "pr-fig4-AB": ("paper_pr", "case fig4", {"margin_fmin_A": 3.0, "margin_fmin_B": 3.0}),
    "pr-fig4-AB-C-100N": (
        "paper_pr",
        "case fig4",
        {"margin_fmin_A": 3.0, "margin_fmin_B": 3.0, "margin_delta_C": 0.05, "margin_fmax": 100.0},
    ),
    "pr-fig3-B": ("paper_pr", "case fig3", {"margin_fmin_B": 1.0}),
    "rr-A": ("paper_rr", "defaults", {"margin_fmin_A": 2.0}),
}
KEYS = [(g, m) for g in GRIDS for m in MODES]
IDS = [f"{g}-{m}" for g, m in KEYS]


def _values(key, over=None):
    return B.grid_values(GRIDS[key], over)


@functools.lru_cache(maxsize=None)
def fmin_grid(key, mode):
    scene, label, mg = GRIDS[key]
    g, model = B.margin_grid(scene, label, mg, mode)
    # the reference read the environment's f_min: only those contacts have one
    assert set(model.fmin) == {k[len("margin_fmin_") :] for k in mg if k.startswith("margin_fmin_")}
    return g


@pytest.mark.parametrize("key,mode", KEYS, ids=IDS)
def test_environment_fmin_bounds_match_lp(key, mode):
    B.assert_grid_matches_lp(fmin_grid(key, mode), "a least normal force at an environment contact")


def _intervals(lib, p, mode, s, sd):
    st, civs, n = lib.bounds_raw(p, mode, s, sd)
    return st, list(civs[: max(0, min(n, lib.MAX_INTERVALS))])


def _differ(a, b):
    return (
        a[0] != b[0]
        or len(a[1]) != len(b[1])
        or any(abs(x[0] - y[0]) + abs(x[1] - y[1]) > 1e-3 for x, y in zip(a[1], b[1]))
    )


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("key", ["pr-fig4-AB", "pr-fig3-B"])
def test_environment_fmin_changes_the_bounds_unlike_a_normal_shift(key, mode):
    """The margin moves the bounds at many points; and the reference with the fixed
    contacts' form at the sliding contacts (f_min n plus the one edge: friction below
    Coulomb's) differs from the C at many of them, so the grid test above tells the two apart."""
    g = fmin_grid(key, mode)
    rest = {k: v for k, v in GRIDS[key][2].items() if not k.startswith("margin_fmin_")}
    p0 = g.lib.params_from(_values(key, rest))
    changed = sum(_differ((r.status, list(r.civs)), _intervals(g.lib, p0, mode, r.s, r.sd)) for r in g.rows)
    model = R.Model(cload.scene_data(g.scene), g.values)
    normal_form, compared = 0, 0
    for r in g.rows[::7]:
        if r.status != g.lib.OK or not r.civs or r.sd == 0.0:
            continue
        ivs = _normal_shift_bounds(r.pp, r.sd, mode, model)
        compared += 1
        normal_form += ivs is None or any(abs(lo - x) + abs(hi - y) > 1e-3 for (lo, hi), (x, y) in zip(ivs, r.civs))
    print(f"{key} {mode}: changed {changed} of {len(g.rows)}; unlike the normal shift at {normal_form} of {compared}")
    assert changed >= len(g.rows) // 10
    assert normal_form >= compared // 10 and compared >= 50


def _normal_shift_bounds(pp, sd, mode, model):
    """The reference's s'' interval moving (sd != 0) with f_min written as an extra normal
    force at every contact (the form a fixed contact gets), not on the sliding edge."""
    motion = 1 if (mode == "paper" or sd > 0) else -1
    iv = R.sdd_interval(pp, sd, motion, -model.sdd_bound, model.sdd_bound, edge_fmin=False)
    return None if iv is None else [iv]


@pytest.mark.parametrize("mode", MODES)
def test_float_build_environment_fmin_matches_lp(mode):
    B.assert_float_grid_matches_lp(
        fmin_grid("pr-fig4-AB-C-100N", mode), cload.require("paper_pr_f32"), "f_min at A and B, delta at C and a cap"
    )


@pytest.mark.parametrize("scene", ["paper_pr", "paper_pr_f32", "paper_rr"])
def test_environment_fmin_parameter_checks(scene):
    lib = cload.require(scene)
    data = cload.scene_data(scene.replace("_f32", ""))
    base = dict(R.parameter_sets(data))["defaults"]
    _, a, b = lib.range(lib.params_from(base))
    s = 0.5 * (a + b)

    def status(**over):
        return lib.bounds_raw(lib.params_from(dict(base, **over)), "consistent", s, 0.5)[0]

    assert status(margin_fmin_A=1.0) in (lib.OK, lib.INFEASIBLE)
    assert status(margin_fmin_A=math.nan) == lib.NONFINITE
    assert status(margin_fmin_A=-1.0) == lib.BAD_PARAM
    assert status(margin_fmin_A=50.0, margin_fmax=40.0) == lib.BAD_PARAM


def test_fig4_with_fmin_at_the_environment_plans_and_every_knot_is_admissible_for_the_lp():
    from codegen import simulate

    mode = "consistent"
    plan, info = simulate.plan_case(
        cload.ROOT / "scenes" / "paper_pr.toml",
        "fig4",
        mode=mode,
        f_max=100.0,
        f_min={"A": 3.0, "B": 3.0},
        generated=cload.GENERATED / "paper_pr",
    )
    d = info["params"]
    assert d["margin_fmin_A"] == 3.0 and d["margin_fmin_B"] == 3.0 and d["margin_fmin_C"] == 0.0
    assert info["status"] == 0
    lib = cload.require("paper_pr")
    model = R.Model(cload.scene_data("paper_pr"), d)
    assert model.fmin == {"A": 3.0, "B": 3.0}
    p = lib.params_from(d)
    _, a, b = lib.range(p)
    from contactgen.api import api

    sc = api.load(cload.GENERATED / "paper_pr", cache_dir=cload.BUILD)
    c = sc.case(1)
    pl = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=sc.params(**d))
    assert pl.ok and pl.duration == info["duration"]
    fails = B.knots_outside_lp(pl, model, lib.qfun(p), a, b, mode, stride=max(1, len(pl.t) // 300))
    assert not fails, f"{len(fails)} knots outside the LP's set:\n" + "\n".join(fails[:10])
    assert np.all(np.isfinite(plan.q_r_ddot))
