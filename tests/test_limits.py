"""The robot's own limits (issue 24; runtime/cc_limits.c, codegen/limits*.py): the generated
bounds of scenes with joint limits against an independent LP (tests/limits_reference.py over
tests/reference.py: the contact cone's LP with the joints' velocity, acceleration and torque rows,
the arm's dynamics written there from the geometry), DOMAIN outside a joint's range at run time,
and non-binding limits leaving the contact bounds as they are."""

import numpy as np
import pytest

import cload
import reference as R

ROOT = cload.ROOT
VALUE_TOL = 1e-6  # interval ends: |C - LP| <= VALUE_TOL * max(1, |LP|)
WIDTH_TOL = 1e-7  # sets narrower than this may disagree on feasibility (tangency)


def _points(rng, a, b, n):
    s = rng.uniform(a, b, n)
    sd = rng.uniform(-1.5, 1.5, n)
    sd[: n // 5] = 0.0
    return s, sd


def _compare(lib, p, values, n, seed, modes=("paper", "consistent")):
    """C bounds vs the reference at n random points per mode: the list of disagreements."""
    model = R.Model(lib_data(lib), values)
    a, b = model.s_range
    qf = lib.qfun(p)
    rng = np.random.default_rng(seed)
    bad, checked = [], 0
    for mode in modes:
        for s, sd in zip(*_points(rng, a + 1e-6, b - 1e-6, n)):
            pp = R.path_point(model, qf, s, a, b)
            if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
                continue
            ref = R.bounds(pp, sd, mode)
            st, civs, k = lib.bounds_raw(p, mode, s, sd)
            civs = [tuple(x) for x in civs[: max(0, k)]] if st == lib.OK else []
            checked += 1
            if not _agree(civs, ref.intervals):
                bad.append((mode, s, sd, st, civs, ref.intervals))
    return bad, checked


def _agree(c, r):
    width = sum(hi - lo for lo, hi in r) + sum(hi - lo for lo, hi in c)
    if len(c) != len(r):
        return width < WIDTH_TOL
    return all(abs(x - y) <= VALUE_TOL * max(1.0, abs(y)) for ci, ri in zip(c, r) for x, y in zip(ci, ri))


def lib_data(lib):
    return cload.scene_data(lib.name)


def test_torque_bounds_agree_with_an_independent_lp():
    """paper_pr_torque (force limit on the rail, torque limit on the revolute joint, link masses,
    the contact C on the arm coupling the torques to C's force): 500 points (250 per mode) with
    fig4's parameters and limits low enough to bind at most points, 120 with fig3's and the
    scene's limits."""
    lib = cload.require("paper_pr_torque")
    sets = dict(R.parameter_sets(lib_data(lib)))
    for label, over, n in (("case fig4", {"f1max": 25.0, "t2max": 4.0}, 250), ("case fig3", {}, 60)):
        vals = dict(sets[label], **over)
        bad, checked = _compare(lib, lib.params_from(vals), vals, n, seed=n)
        assert checked >= 1.6 * n, (label, checked)
        assert not bad, f"{label} {over}: {len(bad)} of {checked} disagree, e.g. {bad[:3]}"


def test_binding_torque_limits_narrow_the_contact_bounds():
    """The test above is not vacuous: with low limits most feasible points are narrower than the
    contact bounds alone (paper_pr with the same parameters)."""
    lib, base = cload.require("paper_pr_torque"), cload.require("paper_pr")
    vals = dict(R.parameter_sets(lib_data(lib))[2][1], f1max=25.0, t2max=4.0)
    p, pb = lib.params_from(vals), base.params_from({k: v for k, v in vals.items() if k in base.param_names})
    narrower = total = 0
    for s in np.linspace(1.05, 1.5, 10):
        for sd in (0.2, 0.6, 1.0):
            st, civs, k = lib.bounds_raw(p, "consistent", s, sd)
            stb, bivs, kb = base.bounds_raw(pb, "consistent", s, sd)
            assert stb == base.OK
            total += 1
            w = sum(hi - lo for lo, hi in civs[:k]) if st == lib.OK else 0.0
            narrower += w < sum(hi - lo for lo, hi in bivs[:kb]) - 1e-6
    assert narrower >= total // 2, (narrower, total)


def test_limits_that_do_not_bind_leave_the_contact_bounds_unchanged():
    lib, base = cload.require("paper_pr_torque"), cload.require("paper_pr")
    vals = dict(R.parameter_sets(lib_data(lib))[2][1], f1max=1e9, t2max=1e9)
    p, pb = lib.params_from(vals), base.params_from({k: v for k, v in vals.items() if k in base.param_names})
    rng = np.random.default_rng(3)
    a, b = lib.api.range(p)
    for mode in ("paper", "consistent"):
        s, sd = _points(rng, a, b, 300)
        x = lib.api.bounds(s, sd, mode=mode, params=p, check=False)
        y = base.api.bounds(s, sd, mode=mode, params=pb, check=False)
        assert np.array_equal(x.status, y.status) and np.array_equal(x.n, y.n)
        assert np.allclose(np.nan_to_num(x.lo), np.nan_to_num(y.lo), rtol=1e-9, atol=1e-9)
        assert np.allclose(np.nan_to_num(x.hi), np.nan_to_num(y.hi), rtol=1e-9, atol=1e-9)


KINEMATIC = """  { name = "q1", type = "prismatic", vmax = "v1", amax = "a1" },
  { name = "q2", type = "revolute", limits = ["-q2lim", "q2lim"], vmax = "2*pi" },"""


@pytest.fixture(scope="module")
def kinematic(tmp_path_factory):
    """paper_pr with velocity, acceleration and position limits (parameters v1, a1, q2lim)."""
    import contactgen

    text = (ROOT / "scenes" / "paper_pr.toml").read_text()
    text = text.replace('name = "paper_pr"', 'name = "lim_kin"')
    text = text.replace(
        """  { name = "q1", type = "prismatic" },
  { name = "q2", type = "revolute" },""",
        KINEMATIC,
    )
    text = text.replace("[object]", "v1 = 0.5\na1 = 3.0\nq2lim = 1.0\n\n[object]", 1)
    d = tmp_path_factory.mktemp("lim")
    f = d / "lim_kin.toml"
    f.write_text(text)
    return contactgen.build(f, cache_dir=d / "cache"), text


def test_velocity_and_acceleration_limits_agree_with_the_reference(kinematic):
    sc, text = kinematic
    import tomllib

    data = tomllib.loads(text)
    values = dict(R.parameter_sets(data)[1][1])
    model = R.Model(data, values)
    p = sc.params(**{k: v for k, v in values.items()})
    a, b = model.s_range
    qf = _qfun(sc, p)
    rng = np.random.default_rng(5)
    s_all, sd_all = _points(rng, a + 1e-6, b - 1e-6, 300)
    empty = 0
    for s, sd in zip(s_all, sd_all):
        pp = R.path_point(model, qf, s, a, b)
        if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
            continue
        ref = R.bounds(pp, sd, "consistent").intervals
        bd = sc.bounds(s, sd, mode="consistent", params=p, check=False)
        c = [(float(bd.lo[i]), float(bd.hi[i])) for i in range(int(bd.n))] if bd.status == 0 else []
        empty += not ref
        assert _agree(c, ref), (s, sd, c, ref)
    assert 10 < empty < 280  # the velocity limits' curve cuts through the sampled box


def _qfun(sc, p):
    def q(s):
        r = sc.path(s, params=p, check=False)
        return np.asarray(r.q, dtype=float)

    return q


def test_a_joint_outside_its_range_is_domain_at_run_time(kinematic):
    """q2lim lowered at run time (the generator checked the defaults): the path, the controls and
    the bounds return DOMAIN where |q2| > q2lim, OK elsewhere."""
    sc, _ = kinematic
    p = sc.params(h=1.0, q2lim=0.3)
    a, b = sc.range(p)
    s = np.linspace(a + 1e-6, b - 1e-6, 60)
    wide = sc.params(h=1.0, q2lim=10.0)
    q2 = np.array([sc.path(x, params=wide).q[4] for x in s])
    out = np.abs(q2) > 0.3
    assert 0 < out.sum() < len(s)
    DOMAIN = 2
    _, st_path = sc._vec3("path", sc.sizes["NQ"], (s,), p, False)
    _, st_ctrl = sc._vec3("controls", sc.sizes["NQ_R"], (s, 0.1 + 0 * s, 0 * s), p, False)
    assert list(st_path) == [DOMAIN if o else 0 for o in out]
    assert list(st_ctrl) == [DOMAIN if o else 0 for o in out]
    for x, o in zip(s, out):
        st = int(sc.bounds(x, 0.0, params=p, check=False).status)
        assert (st == DOMAIN) == bool(o), (x, st)


def test_fig4_plan_is_slower_with_the_arms_limits_and_keeps_them():
    """paper_pr_torque's fig4 (consistent mode, dt 1e-3): the limits make the plan measurably
    slower than paper_pr's (1.0528 s), and 40 of its knots have s'' inside the independent LP's
    bounds (torque rows included)."""
    lib, base = cload.require("paper_pr_torque"), cload.require("paper_pr")
    c, cb = lib.api.case("fig4"), base.api.case("fig4")
    plan = lib.api.plan(c.start, c.goal, params=c.params, mode="consistent")
    ref_plan = base.api.plan(cb.start, cb.goal, params=cb.params, mode="consistent")
    assert plan.duration > 1.5 * ref_plan.duration, (plan.duration, ref_plan.duration)
    vals = dict(R.parameter_sets(lib_data(lib)))["case fig4"]
    model = R.Model(lib_data(lib), vals)
    a, b = model.s_range
    qf = lib.qfun(lib.params_from(vals))
    idx = np.linspace(1, plan.n_knots - 2, 40).astype(int)
    for k in idx:
        s, sd, sdd = float(plan.s[k]), float(plan.s_dot[k]), float(plan.s_ddot[k])
        pp = R.path_point(model, qf, s, a, b)
        ivs = R.bounds(pp, sd, "consistent").intervals
        tol = 1e-4 * model.sdd_bound
        assert any(lo - tol <= sdd <= hi + tol for lo, hi in ivs), (k, s, sd, sdd, ivs)


@pytest.mark.parametrize("a1", [1e6, 3.0])
def test_a_plan_that_must_ride_a_velocity_limit_plans_ok_and_time_optimal(kinematic, a1):
    """paper_pr's fig3 path with |q1'| s_dot <= v1 = 0.5 (the limit's curve 0.5 / |q1'(s)| is 0.31
    at the start, 0.79 at most, far below the contact bounds' MVC): cc_plan rides the curve (it
    returned NO_RETREAT before boundary arcs). Checked independently: the time spent on the arc
    is the quadrature of |q1'(s)| / v1 over it (the path's own derivative, scipy's quad), the
    duration is the dynamic program's (tests/mintime_reference.py over the generated bounds, to
    1e-3), both modes give the same plan, and the limit holds at every knot."""
    import mintime_reference as mr
    from scipy.integrate import quad

    sc, _ = kinematic
    p = sc.params(h=0.3, v1=0.5, a1=a1)
    goal = float(np.pi / 2)
    plans = [sc.plan((0.7, 0.0), (goal, 0.0), params=p, mode=m, dt=1e-3) for m in ("paper", "consistent")]
    assert abs(plans[0].duration - plans[1].duration) < 1e-9, [x.duration for x in plans]
    plan = plans[0]
    q1d = lambda s: abs(float(np.asarray(sc.path(s, params=p).dq, dtype=float)[3]))  # noqa: E731
    use = np.array([q1d(s) * sd / 0.5 for s, sd in zip(plan.s, plan.s_dot)])
    assert use.max() <= 1 + 1e-9, use.max()
    on = np.flatnonzero(use > 1 - 1e-9)
    assert len(on) > 0.3 * plan.n_knots and np.all(np.diff(on) == 1), (len(on), plan.n_knots)
    i, j = on[0], on[-1]
    arc = quad(lambda s: q1d(s) / 0.5, float(plan.s[i]), float(plan.s[j]), epsabs=1e-12, epsrel=1e-12)[0]
    assert abs((plan.t[j] - plan.t[i]) - arc) <= 1e-7 * arc, (plan.t[j] - plan.t[i], arc)
    ref, err, _ = mr.converged(mr.api_bounds(sc, p, "paper"), 0.7, goal, float(sc.range(p)[0]) + 1e-6, retreat=False)
    assert err < 2e-3 * ref and abs(plan.duration - ref) <= 1e-3 * ref, (plan.duration, ref, err)


def test_replanning_on_a_velocity_limit_gives_the_cold_plan(kinematic):
    """cc_replan from states near the plan above (the fig3 path, v1 = 0.5) while it rides the
    limit's curve: the same status and duration as cc_plan from there (1e-9), in both modes (the
    reused goal curve also ends on the curve: it was COARSE_DT, a jump of 1e-3 in s_dot there)."""
    sc, _ = kinematic
    p = sc.params(h=0.3, v1=0.5, a1=1e6)
    ffi, lib, bfn = sc.ffi, sc.lib, sc.fn("cc_bounds")
    a, b = sc.range(p)
    cfg, cap, goal = sc.config(a, b, 1e-3), 16384, float(np.pi / 2)
    work, k = ffi.new("cc_knot[]", 4 * cap), ffi.new("cc_knot *")
    for mode in ("paper", "consistent"):
        ctx = ffi.new(f"{sc.name}_cc_ctx *")
        ctx.p, ctx.mode = p, sc._mode(mode)
        prev, r0 = ffi.new("cc_knot[]", cap), ffi.new("cc_result *")
        assert lib.cc_plan(cfg, bfn, ctx, 0.7, 0.0, goal, 0.0, prev, cap, work, 4 * cap, r0) == 0
        for j in range(5):
            assert lib.cc_eval(prev, r0.n_knots, r0.duration * (j + 0.5) / 10, k) == 0
            s, sd = k.s + 0.005 * (-1) ** j, k.sd * 0.98
            t1, t2 = ffi.new("cc_knot[]", cap), ffi.new("cc_knot[]", cap)
            r1, r2 = ffi.new("cc_result *"), ffi.new("cc_result *")
            st1 = lib.cc_plan(cfg, bfn, ctx, s, sd, goal, 0.0, t1, cap, work, 4 * cap, r1)
            st2 = lib.cc_replan(cfg, bfn, ctx, prev, r0.n_knots, r0, s, sd, goal, 0.0, t2, cap, work, 4 * cap, r2)
            assert st1 == 0 and st2 == 0, (mode, j, st1, st2)
            assert abs(r1.duration - r2.duration) <= 1e-9 * r1.duration, (mode, j, r1.duration, r2.duration)
