"""contactgen's Python API (codegen/api/api.py) for every shipped scene:

* its vectorized calls against the compiled C called one point at a time
  (tests/cload.py: each point's status and outputs, bit for bit, in any shape
  the arrays broadcast to, NaN rows where a point failed);
* its bounds against the independent LP on the Newton-Euler equations
  (tests/reference.py) at phase points across the range;
* plan() against the runtime driven directly (tests/integrator_harness.py)
  and its samples against the LP; the float build against the double;
* statuses that raise StatusError naming the function and the status;
* build(): generation into a cache keyed by the scene's content, reused.
"""

import math

import numpy as np
import pytest

import cload
import reference as R
from contactgen.api import api

SCENES = [n for n, _ in cload.scenes()]
VALUE_TOL = 1e-6  # interval ends against the LP, relative to max(1, |value|)
WIDTH_TOL = 1e-7  # near-tangency: sets narrower than this may disagree on feasibility


@pytest.fixture(scope="module", params=SCENES)
def both(request):
    lib = cload.require(request.param)
    return lib, lib.api


def _phase_points(sc, n=40, seed=3):
    a, b = sc.range()
    rng = np.random.default_rng(seed)
    s = np.concatenate([a + (b - a) * np.linspace(0.0, 1.0, 9), rng.uniform(a, b, n)])
    sd = np.concatenate([np.zeros(9), rng.uniform(-3.5, 3.5, n)])
    sd[::5] = 0.0
    return s, sd


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_vectorized_bounds_equal_single_calls(both, mode):
    lib, sc = both
    s, sd = _phase_points(sc)
    s = np.concatenate([s, [sc.range()[1] + 0.1, np.nan]])  # DOMAIN, NONFINITE
    sd = np.concatenate([sd, [0.0, 0.0]])
    b = sc.bounds(s.reshape(-1, 1), sd.reshape(-1, 1), mode, check=False)  # (N, 1) arrays
    assert b.lo.shape == (len(s), 1, lib.MAX_INTERVALS) and b.n.shape == (len(s), 1)
    for i, (si, sdi) in enumerate(zip(s, sd)):
        st, ivs = lib.bounds(lib.default_params(), mode, si, sdi)
        assert b.status[i, 0] == st, f"{sc.name} s={si} s_dot={sdi}: status {b.status[i, 0]} vs {st}"
        k = len(ivs) if st == 0 else 0
        assert b.n[i, 0] == k
        got = list(zip(b.lo[i, 0, :k], b.hi[i, 0, :k]))
        assert got == ivs, f"{sc.name} s={si} s_dot={sdi}: {got} vs {ivs}"
        assert np.isnan(b.lo[i, 0, k:]).all() and np.isnan(b.hi[i, 0, k:]).all()
    assert set(b.status[-2:, 0]) == {lib.DOMAIN, lib.NONFINITE}


def test_bounds_broadcast_and_extremes(both):
    lib, sc = both
    a, b_ = sc.range()
    s = np.linspace(a, b_, 7)[1:-1]
    sd = np.array([0.0, 0.5])
    b = sc.bounds(s[:, None], sd[None, :], mode="paper")  # (5, 2)
    assert b.status.shape == (5, 2)
    for i in range(5):
        for j in range(2):
            st, ivs = lib.bounds(lib.default_params(), "paper", s[i], sd[j])
            if st == 0:
                assert b.lower[i, j] == ivs[0][0] and b.upper[i, j] == ivs[-1][1]
            else:
                assert math.isnan(b.lower[i, j]) and math.isnan(b.upper[i, j])


def test_vectorized_path_phase_controls_equal_single_calls(both):
    lib, sc = both
    a, b = sc.range()
    s = np.linspace(a, b, 13)
    sd = np.linspace(-1.0, 2.0, 13)
    sdd = np.linspace(3.0, -3.0, 13)
    P, U, C = sc.path(s), sc.phase(s), sc.controls(s, sd, sdd)
    p = lib.default_params()
    for i in range(len(s)):
        st, q, dq, ddq = lib.path(p, s[i])
        assert st == 0
        np.testing.assert_array_equal(P.q[i], q)
        np.testing.assert_array_equal(P.dq[i], dq)
        np.testing.assert_array_equal(P.ddq[i], ddq)
        st, u1, u2, u3 = lib.phase(p, s[i])
        assert st == 0
        np.testing.assert_array_equal(np.stack(U)[:, i], np.stack([u1, u2, u3]))
        st, qr, dqr, ddqr = lib.controls(p, s[i], sd[i], sdd[i])
        assert st == 0
        np.testing.assert_array_equal(np.stack(C)[:, i], np.stack([qr, dqr, ddqr]))
    assert P.q.shape == (13, lib.NQ) and U.u1.shape == (13, lib.NC) and C.q_r.shape == (13, lib.NQ_R)
    # a scalar in, one row out
    assert sc.path(float(s[3])).q.shape == (lib.NQ,)


def test_parameters_reach_the_c(both):
    lib, sc = both
    name = lib.param_names[0]
    value = getattr(lib.default_params(), name) * 1.01
    s = np.linspace(*sc.range(), 9)[2:-2]
    got = sc.path(s, params={name: value}, check=False)
    p = lib.params(**{name: value})
    for i, si in enumerate(s):
        st, q, _, _ = lib.path(p, si)
        if st == 0:
            np.testing.assert_array_equal(got.q[i], q)
    with pytest.raises(KeyError, match="no field"):
        sc.params(no_such_parameter=1.0)


def test_failing_status_raises_naming_it(both):
    lib, sc = both
    a, b = sc.range()
    with pytest.raises(api.StatusError, match=rf"{sc.name}_path returned DOMAIN \(2\) at point 1"):
        sc.path([a, b + 1.0, a])
    with pytest.raises(api.StatusError, match="NONFINITE"):
        sc.bounds([a, np.nan], 0.0)
    with pytest.raises(api.StatusError, match=rf"{sc.name}_check_params returned BAD_PARAM"):
        sc.check_params({"m": -1.0} if "m" in lib.param_names else {lib.param_names[0]: float("nan")})
    r = sc.path([a, b + 1.0], check=False)  # no raise: NaN rows where it failed
    assert np.isnan(r.q[1]).all() and np.isfinite(r.q[0]).all()


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_vectorized_bounds_against_the_lp(both, mode):
    """Independent: the LP on the object's Newton-Euler equations (tests/reference.py)."""
    lib, sc = both
    data = cload.scene_data(sc.name)
    values = R.default_values(data)
    model = R.Model(data, values)
    a, b = sc.range()
    s, sd = _phase_points(sc, n=25, seed=11)
    inner = (s > a + 1e-4) & (s < b - 1e-4)
    s, sd = s[inner], sd[inner]
    got = sc.bounds(s, sd, mode)

    def qfun(x):  # q(s) from the API's own path
        return sc.path(x).q

    compared = 0
    for i in range(len(s)):
        pp = R.path_point(model, qfun, float(s[i]), a, b)
        if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
            continue
        ref = R.bounds(pp, float(sd[i]), mode)
        lp = R.merge(ref.intervals, WIDTH_TOL)
        k = int(got.n[i])
        cc = R.merge(list(zip(got.lo[i, :k], got.hi[i, :k])), WIDTH_TOL)
        where = f"{sc.name} {mode} s={s[i]!r} s_dot={sd[i]!r}: API {cc} LP {lp}"
        if sum(h - l_ for l_, h in lp) < WIDTH_TOL and sum(h - l_ for l_, h in cc) < WIDTH_TOL:
            continue  # a near-tangency either way
        assert bool(lp) == bool(cc), where
        assert len(lp) == len(cc), where
        for (l1, h1), (l2, h2) in zip(cc, lp):
            assert abs(l1 - l2) <= VALUE_TOL * max(1.0, abs(l2)) and abs(h1 - h2) <= VALUE_TOL * max(1.0, abs(h2)), (
                where
            )
        compared += 1
    assert compared >= 20, f"{sc.name}: only {compared} points compared"


# ---------------------------------------------------------------- plans


@pytest.fixture(scope="module")
def paper():
    return cload.require("paper_pr").api


@pytest.mark.parametrize("icase,mode", [(0, "paper"), (1, "paper"), (1, "consistent")])
def test_plan_equals_the_runtime_driven_directly(paper, icase, mode):
    from integrator_harness import get_lib

    L = get_lib()
    c = paper.case(icase)
    plan = paper.plan(c.start, c.goal, dt=1e-3, mode=mode, params=c.params)
    case = L.paper_case(icase, paper.modes[mode])
    cfg = L.config(case["s_min"], case["s_max"], 1e-3)
    st, arr, res, _ = L.plan(cfg, L.lib.pp_bounds, case["ctx"], *case["start"], *case["goal"])
    assert st == 0 and plan.ok
    np.testing.assert_array_equal(np.stack([plan.t, plan.s, plan.s_dot, plan.s_ddot], 1), arr)
    assert plan.duration == res.duration and plan.n_knots == res.n_knots
    assert [(w.kind, w.t, w.s, w.s_dot) for w in plan.switches] == L.switches(res)
    smp = plan.resample(1e-3)
    assert abs(smp.t[-1] - plan.t[-1]) < 1e-12 and np.allclose(np.diff(smp.t[:-1]), 1e-3)
    assert smp.q_r.shape == (len(smp.t), paper.sizes["NQ_R"])
    s_, sd_, _ = plan.at(plan.t[[3, 7]])  # at knot times: the knots
    np.testing.assert_allclose(np.stack([s_, sd_]), np.stack([plan.s[[3, 7]], plan.s_dot[[3, 7]]]), rtol=1e-12)
    # the commands are the scene's controls at the resampled states
    C = paper.controls(smp.s, smp.s_dot, smp.s_ddot, params=c.params)
    np.testing.assert_array_equal(C.q_r_ddot, smp.q_r_ddot)


def test_plan_knots_are_admissible_by_the_lp(paper):
    """Every 30th knot of the Fig 3 plan: its s'' within the LP's admissible set (1e-6); the
    1 kHz samples between knots (s'' linear there) within 2e-3, as tests/test_integrator.py."""
    c = paper.case(0)
    plan = paper.plan(c.start, c.goal, params=c.params)
    smp = plan.resample(1e-3)
    data = cload.scene_data("paper_pr")
    values = dict(R.parameter_sets(data))[f"case {data['case'][0]['name']}"]
    model = R.Model(data, values)
    a, b = paper.range(c.params)
    checked = 0
    for S, Sd, Sdd, step, tol in (
        (plan.s, plan.s_dot, plan.s_ddot, 30, 1e-6),
        (smp.s, smp.s_dot, smp.s_ddot, 97, 2e-3),
    ):
        for k in range(1, len(S) - 1, step):
            s, sd, sdd = float(S[k]), float(Sd[k]), float(Sdd[k])
            pp = R.path_point(model, lambda x: paper.path(x, params=c.params).q, s, a, b)
            ref = R.bounds(pp, sd, "paper")
            assert any(lo - tol * max(1, abs(lo)) <= sdd <= hi + tol * max(1, abs(hi)) for lo, hi in ref.intervals), (
                f"s={s} s_dot={sd}: s''={sdd} outside the LP's {ref.intervals}"
            )
            checked += 1
    assert checked >= 60


def test_plan_failure_raises_with_its_state(paper):
    a, b = paper.range()
    with pytest.raises(api.StatusError, match=r"cc_plan returned BAD_ARG"):
        paper.plan(a + 0.1, a + 0.1)  # goal at the start
    plan = paper.plan(a + 0.1, a + 0.1, check=False)
    assert plan.status_name == "BAD_ARG" and not plan.ok and len(plan.t) == 0
    with pytest.raises(KeyError, match="cc_config has no field"):
        paper.plan(a + 0.1, b - 0.1, no_such_field=1)


def test_float_build_plans_like_the_double():
    if not cload.available("paper_pr_f32"):
        pytest.skip("no generated/paper_pr_f32: run `make generate`")
    f32 = api.load(cload.GENERATED / "paper_pr_f32", cache_dir=cload.BUILD)
    f64 = cload.require("paper_pr").api
    assert f32.single and f32.dtype == np.float32
    c32, c64 = f32.case(0), f64.case(0)
    p32 = f32.plan(c32.start, c32.goal, params=c32.params)
    p64 = f64.plan(c64.start, c64.goal, params=c64.params)
    assert p32.t.dtype == np.float32
    assert abs(p32.duration - p64.duration) <= 1e-3 * p64.duration, (p32.duration, p64.duration)
    s = np.linspace(0.5, 1.5, 11)
    b32, b64 = f32.bounds(s, 0.3), f64.bounds(s, 0.3)
    np.testing.assert_array_equal(b32.status, b64.status)
    np.testing.assert_allclose(b32.lower, b64.lower, rtol=1e-4, atol=1e-4)


# ---------------------------------------------------------------- build()


def test_build_generates_into_a_cache_and_reuses_it(tmp_path, monkeypatch):
    scene = cload.ROOT / "scenes" / "squeeze.toml"
    if not scene.is_file():
        pytest.skip("scenes/squeeze.toml is gone")
    name = cload.scene_data("squeeze")["scene"]["name"]
    sc = api.build(scene, cache_dir=tmp_path)
    assert sc.directory.is_relative_to(tmp_path) and sc.name == name
    # the same C as the checked-in generated/ (but for the scene path in the preamble)
    if cload.available(name):

        def body(p):
            return [ln for ln in p.read_text().splitlines() if "Generated by contactgen" not in ln]

        for ext in (".c", ".h"):
            assert body(sc.directory / f"{name}{ext}") == body(cload.GENERATED / name / f"{name}{ext}")
    s = np.linspace(*sc.range(), 5)
    ref = cload.require(name).api if cload.available(name) else sc
    np.testing.assert_array_equal(sc.bounds(s, 0.2).lo, ref.bounds(s, 0.2).lo)

    # a second build reuses the derivation and the library
    def no_derivation(*a, **k):
        raise AssertionError("derived again although the cache holds this scene")

    monkeypatch.setattr(api, "generate", no_derivation)
    again = api.build(scene, cache_dir=tmp_path)
    assert again.directory == sc.directory and again.so == sc.so
    # another content is another entry (and would derive)
    changed = tmp_path / "changed.toml"
    changed.write_text(scene.read_text() + "\n# a comment changes the key\n")
    with pytest.raises(AssertionError, match="derived again"):
        api.build(changed, cache_dir=tmp_path)


def test_build_single_is_the_float_c(tmp_path):
    scene = cload.ROOT / "scenes" / "squeeze.toml"
    if not scene.is_file():
        pytest.skip("scenes/squeeze.toml is gone")
    f32 = api.build(scene, single=True, cache_dir=tmp_path)
    assert f32.single and f32.name.endswith("_f32") and "float" in (f32.directory / f"{f32.name}.h").read_text()
    f64 = cload.require("squeeze").api
    s = np.linspace(*f64.range(), 9)[1:-1]
    b32, b64 = f32.bounds(s, 0.3), f64.bounds(s, 0.3)
    np.testing.assert_array_equal(b32.status, b64.status)
    np.testing.assert_allclose(b32.lower, b64.lower, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(b32.upper, b64.upper, rtol=1e-4, atol=1e-4)


def test_cache_location(monkeypatch, tmp_path):
    monkeypatch.setenv("CONTACTGEN_CACHE", str(tmp_path / "c"))
    assert api.cache_dir() == tmp_path / "c"
    assert api.cache_dir(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.delenv("CONTACTGEN_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert api.cache_dir() == tmp_path / "xdg" / "contactgen"


def test_build_of_a_bad_scene_names_the_file(tmp_path):
    from contactgen.errors import SceneError

    bad = cload.ROOT / "tests" / "bad_scenes" / "zero_mass.toml"
    with pytest.raises(SceneError, match="zero_mass.toml"):
        api.build(bad, cache_dir=tmp_path)


def test_int_macros_without_eval():
    m = api.int_macros(
        "#define A 3\n#define B (A * 2 + 1) /* c */\n#define C 1u\n#define D __import__('os')\n"
        "#define E 1.5\n#define F (B << 2)\n"
    )
    assert m == {"A": 3, "B": 7, "C": 1, "F": 28}
