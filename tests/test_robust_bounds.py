"""Robust s'' bounds (runtime/cc_robust.c, codegen/api/robust.py, docs/robust.md).

* cc_robust_intersect against a brute-force intersection on a fine grid of s'' (random
  interval sets, including the 5-piece intersections it must cut to 3, keeping a subset);
* cc_robust_bounds' statuses: the first failing set's status passes through, INFEASIBLE
  when the intersection is empty, BAD_ARG, CB_ERROR for a malformed callback answer;
* the sampling reference: fig3's and fig4's box of issue 22 (friction x[0.8, 1.2] at each
  contact, mass x[0.9, 1.1], w, l, h, d +-1 mm), both modes. Every s'' the robust set admits
  must be admissible in every sampled world: 200+ Latin-hypercube interior worlds plus all
  2^8 corners, (a) from the C's bounds of each world (dense: a fine phase grid) and (b, slow)
  from tests/reference.py's LP on the object's Newton-Euler equations with each contact's
  friction angle set directly (not through the margins the robust sets use). The
  conservatism (robust length / the sampled intersection's length) is printed;
* the reductions (a fixed contact's friction at its lower end, the mass left out) give the same
  robust set as the full 2^8 corners (the sampled worlds check both);
* a robust plan for fig4 (both modes) through plan, resample, controls: every knot's s'' is
  admissible in every sampled world (C bounds), its time penalty printed; fig3's goal at rest is
  infeasible for friction at A x0.8 (measured, asserted).
"""

import math

import numpy as np
import pytest

import cload
import reference as R
from contactgen.api import api
from contactgen.api import robust as rb

SCENE_FILE = cload.ROOT / "scenes" / "paper_pr.toml"
BOX = {
    "friction_A": "x[0.8, 1.2]",
    "friction_B": "x[0.8, 1.2]",
    "friction_C": "x[0.8, 1.2]",
    "m": "x[0.9, 1.1]",
    "w": "+-0.001",
    "l": "+-0.001",
    "h": "+-0.001",
    "d": "+-0.001",
}
TOL = 1e-6  # s'' (rad/s^2): an admitted end may lie this far outside a world's set (LP/solver noise)
N_LHS = 200


@pytest.fixture(scope="module")
def sc():
    return api.load(cload.GENERATED / "paper_pr", cache_dir=cload.BUILD)


# ---------------------------------------------------------------- the intersection


def _c_intersect(sc, a, b):
    ffi = sc.ffi
    A, B, O = ffi.new("double[3][2]", a or [[0, 0]]), ffi.new("double[3][2]", b or [[0, 0]]), ffi.new("double[3][2]")
    n = ffi.new("int *")
    st = sc.lib.cc_robust_intersect(A, len(a), B, len(b), O, n)
    return st, [(O[i][0], O[i][1]) for i in range(n[0])]


def _random_set(rng, k):
    x = np.sort(rng.choice(np.arange(0, 40), size=2 * k, replace=False)) / 4.0
    return [(float(x[2 * i]), float(x[2 * i + 1])) for i in range(k)]


def _member(ivs, x):
    return np.any([(lo <= x) & (x <= hi) for lo, hi in ivs], axis=0) if ivs else np.zeros_like(x, bool)


def test_intersect_matches_brute_force(sc):
    rng = np.random.default_rng(5)
    grid = np.linspace(-0.5, 10.5, 4401)  # step 1/400: every end (multiples of 1/4) is on it
    cut = 0
    for _ in range(400):
        a, b = _random_set(rng, rng.integers(0, 4)), _random_set(rng, rng.integers(0, 4))
        st, out = _c_intersect(sc, a, b)
        assert st == 0
        truth = _member(a, grid) & _member(b, grid)
        got = _member(out, grid)
        assert not np.any(got & ~truth), (a, b, out)  # never more than the intersection
        assert len(out) <= 3 and all(lo <= hi for lo, hi in out)
        assert all(out[i][1] < out[i + 1][0] for i in range(len(out) - 1))
        n_true = sum(1 for i in range(1, grid.size) if truth[i] and not truth[i - 1]) + int(truth[0])
        if n_true <= 3:
            assert np.array_equal(got, truth), (a, b, out)
        else:
            cut += 1  # cut to 3: the lowest and the highest piece are kept
            assert out[0][0] == grid[truth][0] and out[-1][1] == grid[truth][-1]
    assert cut > 0  # the case of more than 3 pieces was exercised


def test_intersect_five_pieces(sc):
    a = [(0.0, 1.0), (2.0, 3.0), (4.0, 5.0)]
    b = [(0.5, 2.1), (2.9, 4.05), (4.9, 6.0)]
    st, out = _c_intersect(sc, a, b)  # true: [.5,1] [2,2.1] [2.9,3] [4,4.05] [4.9,5]
    assert st == 0 and out == [(0.5, 1.0), (2.0, 2.1), (4.9, 5.0)]  # ends kept, widest interior (0.1)


# ---------------------------------------------------------------- statuses


def _robust_ctx(sc, params_list, mode=1):
    ffi, N = sc.ffi, sc.name
    pp, pc = ffi.new(f"{N}_prepared[]", len(params_list)), ffi.new(f"{N}_cc_pctx[]", len(params_list))
    ptr = ffi.new("void *[]", len(params_list))
    for k, p in enumerate(params_list):
        assert sc.fn("prepare")(p, pp + k) == 0
        pc[k].pp, pc[k].mode, ptr[k] = pp + k, mode, pc + k
    r = ffi.new("cc_robust_ctx *")
    r.fn, r.ctx, r.n_sets = sc.fn("cc_bounds_prepared"), ptr, len(params_list)
    return r, (pp, pc, ptr)


def _call(sc, r, s, sd):
    out, n = sc.ffi.new("double[3][2]"), sc.ffi.new("int *")
    st = sc.lib.cc_robust_bounds(r, s, sd, out, n)
    return st, [(out[i][0], out[i][1]) for i in range(n[0])]


def _fake_ctx(sc, answers):
    """A cc_robust_ctx over Python callbacks: answers[k] = (status, intervals) of set k."""
    ffi = sc.ffi
    calls = []

    @ffi.callback("int(const void *, double, double, double[][2], int *)")
    def fake(ctx, s, sd, lohi, n):
        k = int(ffi.cast("intptr_t", ctx)) - 1
        calls.append(k)
        st, ivs = answers[k]
        for i, (lo, hi) in enumerate(ivs):
            lohi[i][0], lohi[i][1] = lo, hi
        n[0] = len(ivs)
        return st

    ptr = ffi.new("void *[]", [ffi.cast("void *", k + 1) for k in range(len(answers))])
    r = ffi.new("cc_robust_ctx *")
    r.fn, r.ctx, r.n_sets = fake, ptr, len(answers)
    return r, (fake, ptr), calls


@pytest.mark.parametrize(
    "answers,status,ivs,n_calls",
    [
        ([(0, [(-1, 1)]), (0, [(0.5, 2)])], 0, [(0.5, 1)], 2),
        ([(0, [(-1, 0)]), (0, [(0.5, 2)]), (0, [(0, 1)])], 1, [], 2),  # empty: stops at once
        ([(0, [(-1, 1)]), (1, []), (2, [])], 1, [], 2),  # the first failing status passes through
        ([(0, [(-1, 1)]), (7, []), (1, [])], 7, [], 2),
        ([(0, [(-3, -2), (0, 0), (1, 3)]), (0, [(-2.5, 0), (2, 4)])], 0, [(-2.5, -2), (0, 0), (2, 3)], 2),
        ([(0, [(-1, 1)]), (0, [])], 11, [], 2),  # OK with no interval: malformed
        ([(0, [(1, -1)])], 11, [], 1),  # lo > hi
        ([(0, [(0, 1), (0.5, 2)])], 11, [], 1),  # overlapping
        ([(0, [(math.nan, 1)])], 11, [], 1),
        ([(0, [(0, 1), (2, 3), (4, 5), (6, 7)])], 11, [], 1),  # more than CC_MAX_INTERVALS
    ],
)
def test_statuses(sc, answers, status, ivs, n_calls):
    r, keep, calls = _fake_ctx(sc, answers)
    st, got = _call(sc, r, 1.0, 0.3)
    assert (st, got, len(calls)) == (status, ivs, n_calls)


def test_bad_args(sc):
    r, keep, calls = _fake_ctx(sc, [(0, [(-1, 1)])])
    assert _call(sc, r, 1.0, 0.3)[0] == 0
    r.n_sets = 0
    assert _call(sc, r, 1.0, 0.3)[0] == 6
    r.n_sets, r.fn = 1, sc.ffi.NULL
    assert _call(sc, r, 1.0, 0.3)[0] == 6
    out, n = sc.ffi.new("double[3][2]"), sc.ffi.new("int *")
    assert sc.lib.cc_robust_bounds(sc.ffi.NULL, 1.0, 0.3, out, n) == 6


def test_domain_of_one_set_passes_through(sc):
    nominal, short = sc.params(), sc.params(d=0.9)  # d = 0.9: the range starts later
    a, _ = sc.range(short)
    r, keep = _robust_ctx(sc, [nominal, short])
    s = 0.5 * (sc.range(nominal)[0] + a)  # in nominal's range, outside short's
    assert sc.bounds(s, 0.5, params=nominal).status == 0
    assert _call(sc, r, s, 0.5)[0] == 2
    assert _call(sc, r, 1.0, 100.0)[0] == 1  # above the MVC: INFEASIBLE
    st, ivs = _call(sc, r, 1.0, 0.3)
    b0, b1 = sc.bounds(1.0, 0.3, params=nominal), sc.bounds(1.0, 0.3, params=short)
    assert st == 0 and ivs == [(max(b0.lower, b1.lower), min(b0.upper, b1.upper))]


# ---------------------------------------------------------------- the sampling reference


def lhs(rng, n, d):
    """Latin hypercube in [0, 1]^d: n points, one in each of n strata per axis."""
    u = (rng.random((n, d)) + np.arange(n)[:, None]) / n
    for j in range(d):
        u[:, j] = u[rng.permutation(n), j]
    return u


def box_points(sc, params, n_lhs=N_LHS, seed=22):
    """{key: value} world points: every corner of BOX (2^8) then n_lhs interior LHS points."""
    nominal = sc.param_dict(params)
    keys = list(BOX)
    ends = [
        rb.interval(k, BOX[k], math.tan(nominal["alpha"]) if k.startswith("friction_") else nominal[k]) for k in keys
    ]
    pts = [dict(zip(keys, c)) for c in np.array(np.meshgrid(*ends, indexing="ij")).reshape(len(keys), -1).T]
    u = lhs(np.random.default_rng(seed), n_lhs, len(keys))
    pts += [{k: lo + ui * (hi - lo) for k, (lo, hi), ui in zip(keys, ends, row)} for row in u]
    return nominal, pts


def phase_grid(rng_s, mode, n_s=60):
    a, b = rng_s
    s = np.linspace(a + 1e-4, b - 1e-4, n_s)
    sds = [0.0, 0.3, 1.0, 2.0] + ([-0.3, -1.0] if mode == "consistent" else [])
    S, SD = np.meshgrid(s, sds, indexing="ij")
    return S.ravel(), SD.ravel()


def measure(robust_b, world_bs):
    """(misses, fractions): robust intervals not inside a world's set (beyond TOL), and per point
    robust length / length of the worlds' intersection (where that is positive)."""
    misses, frac = [], []
    for i in range(robust_b.n.size):
        rob = [(robust_b.lo[i, k], robust_b.hi[i, k]) for k in range(robust_b.n[i])]
        inter = None
        for w, wb in enumerate(world_bs):
            ws = [(wb.lo[i, k], wb.hi[i, k]) for k in range(wb.n[i])]
            for lo, hi in rob:
                if not any(a - TOL <= lo and hi <= b + TOL for a, b in ws):
                    misses.append((i, w, (lo, hi), ws))
            inter = (
                ws
                if inter is None
                else [(max(a, c), min(b, d)) for a, b in inter for c, d in ws if max(a, c) <= min(b, d)]
            )
        L = sum(hi - lo for lo, hi in inter)
        if L > 1e-9:
            frac.append(sum(hi - lo for lo, hi in rob) / L)
    return misses, np.array(frac)


def world_params(sc, nominal, pt):
    """A world's C parameter set: friction per contact through facts of the scene (robust.realize)."""
    return sc.params(**rb.realize(pt, nominal, rb.scene_facts(SCENE_FILE)))


CASES = [(0, "fig3"), (1, "fig4")]


@pytest.mark.parametrize("mode", ["paper", "consistent"])
@pytest.mark.parametrize("case,label", CASES)
def test_robust_inside_every_sampled_world_c(sc, case, label, mode):
    """(a) dense: the robust set against the C bounds of 2^8 corners + 200 LHS worlds, on 60 s x 4-6 s_dot."""
    c = sc.case(case)
    rob = sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE)
    full = sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE, reduce=False)
    assert rob.K == 64 and full.K == 256
    S, SD = phase_grid(rob.s_range, mode)
    r, rf = rob.bounds(S, SD), full.bounds(S, SD)
    nominal, pts = box_points(sc, c.params)
    worlds = [sc.bounds(S, SD, mode=mode, params=world_params(sc, nominal, pt)) for pt in pts]
    misses, frac = measure(r, worlds)
    misses_f, frac_f = measure(rf, worlds)
    print(
        f"\n{label} {mode}: {S.size} points, {len(pts)} worlds; reduced (64 sets): {len(misses)} misses, "
        f"admitted/true median {np.median(frac):.4f} worst {frac.min():.4f}; "
        f"full (256): {len(misses_f)} misses, worst {frac_f.min():.4f}"
    )
    assert not misses, misses[:3]
    assert (
        np.array_equal(r.n, rf.n)
        and np.allclose(r.lo, rf.lo, equal_nan=True)
        and np.allclose(r.hi, rf.hi, equal_nan=True)
    )  # the reductions lose nothing here


# ---------------------------------------------------------------- (b) the LP reference


def reference_model(data, nominal, pt):
    """tests/reference.py's model of one world: the box's values, each contact's friction angle set
    on the contact itself (atan of its mu), not through margins."""
    vals = dict(nominal)
    vals.update({k: v for k, v in pt.items() if not k.startswith("friction_")})
    model = R.Model(data, vals)
    for c in model.contacts:
        if f"friction_{c.name}" in pt:
            c.alpha = math.atan(pt[f"friction_{c.name}"])
    return model, vals


def _inside(ivs, lo, hi, tol):
    return any(a - tol <= lo and hi <= b + tol for a, b in ivs)


def lp_misses(sc, rob, mode, nominal, pts, s_vals, sds):
    """Robust intervals not inside a world's LP set, and the points checked."""
    data = cload.scene_data("paper_pr")
    S, SD = np.meshgrid(s_vals, sds, indexing="ij")
    r = rob.bounds(S.ravel(), SD.ravel())
    rob_ivs = [[(r.lo[i, k], r.hi[i, k]) for k in range(r.n[i])] for i in range(r.n.size)]
    misses, checked = [], 0
    a, b = rob.s_range
    for pt in pts:
        model, vals = reference_model(data, nominal, pt)
        p = sc.params(**{k: v for k, v in vals.items() if k in sc.param_names})
        qf = lambda s, p=p: sc.path(s, params=p).q  # noqa: E731
        for i_s, s in enumerate(s_vals):
            pp = R.path_point(model, qf, float(s), *sc.range(p))
            if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
                continue
            for j, sd in enumerate(sds):
                ivs = R.merge(R.bounds(pp, float(sd), mode).intervals, 1e-9)
                for lo, hi in rob_ivs[i_s * len(sds) + j]:
                    checked += 1
                    if not _inside(ivs, lo, hi, TOL * max(1.0, abs(lo), abs(hi))):
                        misses.append((s, sd, (lo, hi), ivs, pt))
    return misses, checked


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["paper", "consistent"])
@pytest.mark.parametrize("case,label", CASES)
def test_robust_inside_every_sampled_world_lp(sc, case, label, mode):
    """(b) the LP reference: 200 LHS worlds + 24 random corners, 8 s x 3-4 s_dot."""
    c = sc.case(case)
    rob = sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE)
    nominal, pts = box_points(sc, c.params)
    rng = np.random.default_rng(case)
    worlds = [pts[i] for i in rng.choice(256, 24, replace=False)] + pts[256:]
    a, b = rob.s_range
    s_vals = np.linspace(a + 0.01, b - 0.01, 8)  # the FD stencil (3 x 2 mm) stays inside every range
    sds = [0.0, 0.3, 1.0] + ([-0.3] if mode == "consistent" else [])
    misses, checked = lp_misses(sc, rob, mode, nominal, worlds, s_vals, sds)
    print(f"\n{label} {mode}: {checked} (interval, world) checks against the LP, {len(misses)} misses")
    assert checked > 0.9 * len(worlds) * len(s_vals) * len(sds)
    assert not misses, misses[:3]


# ---------------------------------------------------------------- robust plans


def _plan_checked(sc, case, mode, n_lhs=200):
    c = sc.case(case)
    rob = sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE)
    nom = sc.plan(c.start, c.goal, params=c.params, mode=mode)
    plan = sc.plan(c.start, c.goal, params=c.params, mode=mode, robust=rob)
    nominal, pts = box_points(sc, c.params, n_lhs=n_lhs)
    s, sd, sdd = plan.s, plan.s_dot, plan.s_ddot
    keep = np.r_[s[1:] != s[:-1], True]  # of a pair of knots at one s (a left limit), the second
    bad = []
    for pt in pts:
        wb = sc.bounds(s, sd, mode=mode, params=world_params(sc, nominal, pt))
        for i in np.flatnonzero(keep):
            ws = [(wb.lo[i, k], wb.hi[i, k]) for k in range(wb.n[i])]
            tol = 1e-6 * max(1.0, abs(sdd[i]))
            if not _inside(ws, sdd[i], sdd[i], tol):
                bad.append((i, s[i], sd[i], sdd[i], ws))
    return nom, plan, bad, rob


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["paper", "consistent"])
@pytest.mark.filterwarnings("ignore::contactgen.api.api.PaperModeWarning")
def test_fig4_robust_plan_admissible_in_every_world(sc, mode):
    nom, plan, bad, rob = _plan_checked(sc, 1, mode)
    print(
        f"\nfig4 {mode}: nominal {nom.duration:.4f} s, robust {plan.duration:.4f} s "
        f"(+{100 * (plan.duration / nom.duration - 1):.1f} %), {plan.n_knots} knots, {len(bad)} inadmissible"
    )
    assert plan.ok and plan.duration >= nom.duration - 1e-9
    assert not bad, bad[:3]
    smp = plan.resample(1e-3)  # the pipeline: resample with the (nominal) robot commands
    assert smp.q_r.shape == (smp.t.size, sc.sizes["NQ_R"]) and np.all(np.isfinite(smp.q_r))
    assert abs(smp.t[-1] - plan.duration) < 1e-12


def test_fig4_robust_plan_float_build():
    """The float build plans with the robust bounds too (CC_SINGLE runtime)."""
    f32 = api.load(cload.GENERATED / "paper_pr_f32", cache_dir=cload.BUILD)
    c = f32.case(1)
    rob = f32.robust(BOX, params=c.params, scene_file=SCENE_FILE)
    plan = f32.plan(c.start, c.goal, params=c.params, robust=rob, dt=2e-3)
    nom = f32.plan(c.start, c.goal, params=c.params, dt=2e-3)
    assert plan.ok and plan.duration > nom.duration
    assert np.all(np.isfinite(plan.resample(1e-3).q_r))


def test_fig3_goal_not_robust_to_floor_friction(sc):
    """fig3's rest at pi/2 does not survive friction at B (the floor) x0.8: the robust plan fails at
    its goal, and the LP reference agrees: at pi/2 with mu_B x0.8 no static equilibrium (full cones)
    and no s'' <= 0 at rest; with friction at B alone in x[1, 1.2] it plans."""
    c = sc.case(0)
    rob = sc.robust(BOX, params=c.params, scene_file=SCENE_FILE)
    plan = sc.plan(c.start, c.goal, params=c.params, robust=rob, check=False)
    assert not plan.ok and plan.phase_name == "GOAL"
    data = cload.scene_data("paper_pr")
    nominal = sc.param_dict(c.params)
    model, vals = reference_model(data, nominal, {"friction_B": 0.8 * math.tan(nominal["alpha"])})
    qf = lambda s: sc.path(s, params=c.params).q  # noqa: E731
    a, b = sc.range(c.params)
    pp = R.path_point(model, qf, b - 1e-6, a, b)
    ivs = R.bounds(pp, 0.0, "consistent").intervals
    assert ivs and min(lo for lo, _ in ivs) > 0.1  # must accelerate forward: no rest at the goal
    assert sc.plan(
        c.start,
        c.goal,
        params=c.params,
        robust=sc.robust({"friction_B": "x[1, 1.2]"}, params=c.params, scene_file=SCENE_FILE),
    ).ok


# ---------------------------------------------------------------- the reductions with force limits


@pytest.mark.parametrize(
    "limits,k_reduced",
    [
        ({"margin_fmin_C": 0.5}, 2),
        ({"margin_fmax": 60.0}, 2),
        ({"margin_fmin_C": 0.5, "margin_fmax": 60.0}, 4),
        ({"margin_fmin_A": 0.3}, 2),
    ],
)
def test_reductions_with_force_limits(sc, limits, k_reduced):
    """R1 and R3 (docs/robust.md): with f_min the mass's lower end, with f_max its upper end, with both
    both ends; a fixed contact's friction its lower end. Reduced = all 8 corners on the grid, and
    both inside the C bounds of 100 LHS worlds of the box."""
    box = {"m": "x[0.9, 1.1]", "friction_C": "x[0.8, 1.2]", "w": "+-0.001"}
    for case in (0, 1):
        p = sc.params(**{**sc.param_dict(sc.case(case).params), **limits})
        for mode in ("paper", "consistent"):
            r = sc.robust(box, params=p, mode=mode, scene_file=SCENE_FILE)
            f = sc.robust(box, params=p, mode=mode, scene_file=SCENE_FILE, reduce=False)
            assert (r.K, f.K) == (k_reduced, 8)
            S, SD = phase_grid(r.s_range, mode, 80)
            br, bf = r.bounds(S, SD), f.bounds(S, SD)
            assert np.array_equal(br.n, bf.n)
            assert np.allclose(br.lo, bf.lo, atol=1e-9, equal_nan=True)
            assert np.allclose(br.hi, bf.hi, atol=1e-9, equal_nan=True)
            nominal = sc.param_dict(p)
            u = lhs(np.random.default_rng(case), 100, 3)
            ends = [
                (0.9 * nominal["m"], 1.1 * nominal["m"]),
                (0.8 * math.tan(nominal["alpha"]), 1.2 * math.tan(nominal["alpha"])),
                (nominal["w"] - 0.001, nominal["w"] + 0.001),
            ]
            pts = [{k: lo + x * (hi - lo) for k, x, (lo, hi) in zip(("m", "friction_C", "w"), row, ends)} for row in u]
            misses, _ = measure(br, [sc.bounds(S, SD, mode=mode, params=world_params(sc, nominal, pt)) for pt in pts])
            assert not misses, misses[:2]


# ---------------------------------------------------------------- the scene's table and the API's errors


def test_scene_table_is_the_default_box(sc, tmp_path):
    from contactgen.scene import scene as scn

    f = tmp_path / "paper_pr.toml"
    f.write_text(SCENE_FILE.read_text() + '\n[uncertainty]\nfriction_B = "x[0.8, 1.2]"\nw = "+-0.001"\n')
    assert scn.load(f).uncertainty == {"friction_B": "x[0.8, 1.2]", "w": "+-0.001"}
    c = sc.case(1)
    from_table = sc.robust(params=c.params, scene_file=f)
    given = sc.robust({"friction_B": "x[0.8, 1.2]", "w": "+-0.001"}, params=c.params, scene_file=SCENE_FILE)
    assert from_table.values == given.values and from_table.K == 4
    with pytest.raises(rb.BoxError, match="box: empty"):
        sc.robust(params=c.params, scene_file=SCENE_FILE)  # paper_pr.toml has no table


@pytest.mark.parametrize(
    "box,words",
    [
        ({"friction_Q": "x[0.8, 1.2]"}, "uncertainty friction_Q: no contact 'Q'"),
        ({"q": "+-1"}, "uncertainty q: not a parameter field"),
        ({"margin_delta": "+-0.1"}, "uncertainty margin_delta: not a parameter field"),
        ({"w": "x[1.2, 0.8]"}, "uncertainty w: 'x[1.2, 0.8]' needs 0 < a <= b"),
        ({"w": [0.2, 0.3]}, "does not hold the nominal value 0.1"),
        ({"w": "+-nan"}, "is not finite"),
        ({"alpha": "+-0.01", "friction_A": "x[0.8, 1.2]"}, "friction parameter 'alpha' is also used elsewhere"),
    ],
)
def test_bad_boxes_name_the_entry(sc, box, words):
    with pytest.raises(rb.BoxError, match=words.replace("[", r"\[").replace("]", r"\]")):
        sc.robust(box, scene_file=SCENE_FILE)


def test_realize_sets_each_contacts_angle(sc):
    """A world's friction per contact (robust.realize) is the angle asked for, read back through the
    C's own check of the margins: NAME_check_params accepts it and the effective angle
    alpha - margin_delta_c is atan(mu_c)."""
    nominal = sc.param_dict()
    facts = rb.scene_facts(SCENE_FILE)
    mus = {"friction_A": 0.25, "friction_B": 0.37, "friction_C": 0.31}
    v = rb.realize(mus, nominal, facts)
    sc.check_params(v)
    for c in "ABC":
        assert v["alpha"] - v["margin_delta"] - v[f"margin_delta_{c}"] == pytest.approx(math.atan(mus[f"friction_{c}"]))
