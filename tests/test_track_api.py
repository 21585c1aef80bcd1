"""contactgen.Tracker (codegen/api/track.py): runtime/cc_track from Python (docs/tracking.md, "From Python").

1. Its ticks equal tests/track_ref.py's RefTrack (the documented equations in NumPy, with the
   scene's unprepared NAME_bounds / NAME_controls: independent of cc_track.c and of the
   prepared adaptor the Tracker passes) on fig3's and fig4's plans, fed noisy, delayed, seeded
   measurements: relative 1e-12 in double, 1e-5 in float (test_cc_track.py's tolerances).
2. The knots it tracks are the plan at the command period (checked against track_ref's own
   Hermite of the plan's knots), in memory it owns: the Plan can be deleted and freed.
3. TrackConfig's rules are the C's (Hypothesis: the verdict of cc_track_config_check on random
   configurations near every boundary); a bad field is a ValueError naming it; bad
   measurements, knots and parameters are named.
4. No route from a world into a tracker: its inputs after construction are the measurements,
   its parameters a copy, its contexts its own memory.
5. docs/tracking.md's example runs.
"""

import dataclasses
import gc
import inspect
import math
import re
import weakref
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contactgen
import test_cc_track as tct
import track_ref as tr
from contactgen.api import track

ROOT = Path(__file__).resolve().parent.parent
F = tr.FLAGS
TOL = {"paper_pr": 1e-12, "paper_pr_f32": 1e-5}


@pytest.fixture(scope="module")
def scenes():
    return {n: tr.load(n, ROOT) for n in ("paper_pr", "paper_pr_f32")}


@pytest.fixture(scope="module")
def sc64(scenes):
    return scenes["paper_pr"]


def fig(sc, case):
    c = sc.case(case)
    return c, sc.plan(c.start, c.goal, params=c.params)


def reference(sc, tracker, params):
    cfg = dataclasses.asdict(tracker.config)
    cfg["clip"] = int(cfg["clip"])
    return tr.RefTrack(sc, tracker.knots, params, tracker.mode, cfg)


def assert_row(r, st_ref, o, tol, i):
    assert r.status == st_ref == tr.OK, (i, r.status, st_ref)
    assert r.flags == o["flags"], (i, r.flag_names, o["flags"])
    for f in tr.FIELDS:
        assert tct.close(getattr(r, f), o[f], tol), (i, f, getattr(r, f), o[f])
    for f, g in (("q_r", "q"), ("q_r_dot", "dq"), ("q_r_ddot", "ddq")):
        assert tct.close(getattr(r, f), o[g], tol), (i, f)


# ------------------------------------------------------------------ 1. against the reference
@pytest.mark.parametrize("name", ["paper_pr", "paper_pr_f32"])
@pytest.mark.parametrize("case,scale,seed,with_sd", [(0, 0.93, 11, False), (0, 1.08, 12, True), (1, 0.95, 13, False)])
def test_ticks_match_reference(scenes, name, case, scale, seed, with_sd):
    sc = scenes[name]
    c, plan = fig(sc, case)
    tk = contactgen.Tracker(sc, plan, params=c.params)
    ref = reference(sc, tk, c.params)
    K = np.stack([plan.t, plan.s, plan.s_dot, plan.s_ddot], axis=1).astype(float)
    seen = 0
    for i, (s, t, now, sd) in enumerate(tct.sequences(K, seed, scale, n=3000, with_sd=with_sd)):
        r = tk.tick(s, t, now, sd)
        rst, o = ref.tick(s, t, now, sd)
        assert_row(r, rst, o, TOL[name], i)
        assert r.flag_names == track.flag_names(o["flags"])
        seen |= r.flags
        if r.has("DONE"):
            break
    assert seen & F["DONE"] and seen & F["NO_MEAS"] and seen & F["RATE_SAT"], track.flag_names(seen)
    if case == 1:
        assert ref.K[:, 2].min() < 0  # fig4 moves backward first: the lead's sign is exercised


@pytest.mark.parametrize("name", ["paper_pr", "paper_pr_f32"])
def test_run_matches_reference(scenes, name):
    """run() over arrays, from a reset state, row by row against the reference (fig4)."""
    sc = scenes[name]
    c, plan = fig(sc, 1)
    tk = contactgen.Tracker(sc, plan, params=c.params)
    tk.tick(0.5, 0.0, 0.0)
    tk.reset()
    K = np.stack([plan.t, plan.s, plan.s_dot, plan.s_ddot], axis=1).astype(float)
    seq = tct.sequences(K, 21, 1.05, n=1300)
    s, t, now = (np.array([q[j] for q in seq]) for j in range(3))
    out = tk.run(now, s, t)
    ref = reference(sc, tk, c.params)
    assert out.q_r.shape == (len(seq), sc.sizes["NQ_R"]) and out.q_r.dtype == sc.dtype
    for i in range(len(seq)):
        rst, o = ref.tick(s[i], t[i], now[i])
        row = tk_row(out, i)
        assert_row(row, rst, o, TOL[name], i)
    assert out.flags[-1] & F["DONE"]


def tk_row(out, i):
    vals = {f: getattr(out, f)[i] for f in out._fields}
    return track.TrackResult(
        vals["status"],
        "",
        (),
        vals["flags"],
        *[vals[f] for f in track._SCALARS[1:]],
        vals["q_r"],
        vals["q_r_dot"],
        vals["q_r_ddot"],
        None,
    )


def test_knots_are_the_plan_at_the_command_period(scenes, sc64):
    """t_k = k period up to the end; s, s_dot, s_ddot the plan's there (track_ref's own Hermite);
    a double plan tracked by the float build: the double plan resampled at the float period
    (1e-3 rounded to float), rounded to float."""
    c, plan = fig(sc64, 0)
    K0 = np.stack([plan.t, plan.s, plan.s_dot, plan.s_ddot], axis=1)
    for period in (1e-3, 2.5e-3):
        tk = contactgen.Tracker(sc64, plan, config=dict(period=period))
        K = tk.knots
        n = len(K)
        assert n == math.floor(plan.duration / period) + 1 + (plan.duration % period > 0)
        assert np.allclose(K[:-1, 0], np.arange(n - 1) * period, rtol=0, atol=1e-15)
        assert K[-1, 0] == plan.t[-1]
        for k in K[:: max(n // 200, 1)]:
            assert np.allclose(tr.plan_eval(K0, k[0], np.float64), k[1:], rtol=0, atol=1e-12), k
    k32 = contactgen.Tracker(scenes["paper_pr_f32"], plan, params=c.params).knots
    p32 = float(np.float32(1e-3))
    assert k32.dtype == np.float32 and p32 != 1e-3
    assert np.array_equal(k32, contactgen.Tracker(sc64, plan, config=dict(period=p32)).knots.astype(np.float32))


# ------------------------------------------------------------------ 2. memory
def _tracker_of_a_plan(sc64):
    c, plan = fig(sc64, 0)
    tk = contactgen.Tracker(sc64, plan, params=c.params)
    return tk, weakref.ref(plan), weakref.ref(plan._traj), tk.knots


def test_knots_live_in_the_trackers_memory(sc64):
    tk, plan_ref, traj_ref, K = _tracker_of_a_plan(sc64)
    gc.collect()
    assert plan_ref() is None and traj_ref() is None  # the Plan and its C knots are freed
    junk = [sc64.ffi.new("cc_knot[]", 2000) for _ in range(20)]  # reuse the freed memory
    for j in junk:
        sc64.ffi.buffer(j)[:] = np.full(8000, np.nan).tobytes()
    ffi = sc64.ffi
    assert int(ffi.cast("uintptr_t", tk._ts.plan)) == int(ffi.cast("uintptr_t", tk._knots))
    twin = contactgen.Tracker(sc64, K, params=sc64.case(0).params)  # the same knots as an array
    for k in range(1700):
        t = k * 1e-3
        s = tr.plan_eval(K, 0.95 * t, np.float64)[0]
        a, b = tk.tick(s, t, t), twin.tick(s, t, t)
        assert a.ok and a[3:-4] == b[3:-4] and np.array_equal(a.q_r, b.q_r), k
    assert a.has("DONE")


# ------------------------------------------------------------------ 3. configuration
def c_verdict(sc, fields):
    """cc_track_config_check of cc_track_config_default(period) with these fields set."""
    cfg = sc.ffi.new("cc_track_config *")
    period = fields.get("period", 1e-3)
    sc.lib.cc_track_config_default(cfg, period)
    for k, v in fields.items():
        if v is not None:
            setattr(cfg, k, int(v) if k == "clip" else float(v))
    return sc.lib.cc_track_config_check(cfg)


@pytest.mark.parametrize("name", ["paper_pr", "paper_pr_f32"])
@pytest.mark.parametrize("period", [1e-3, 4e-3])
def test_config_defaults_are_the_cs(scenes, name, period):
    sc = scenes[name]
    cfg = sc.ffi.new("cc_track_config *")
    assert sc.lib.cc_track_config_default(cfg, period) == tr.OK
    got = contactgen.TrackConfig(period=period).resolve(sc)
    for f in dataclasses.fields(got):
        want = getattr(cfg, f.name)
        assert getattr(got, f.name) == (bool(want) if f.name == "clip" else want), f.name
    assert got.dt_max == pytest.approx(10 * period, rel=1e-6)


BAD_TYPES = [("alpha", "0.1"), ("alpha", True), ("period", None), ("clip", 2), ("clip", 0.5), ("latency", [0.0])]


@pytest.mark.parametrize(
    "field,value",
    tct.BAD_FIELDS + BAD_TYPES + [(f, v) for f in tr.default_config_fields() for v in (math.nan, -math.inf)],
)
def test_bad_config_names_the_field(sc64, field, value):
    with pytest.raises(ValueError) as e:
        contactgen.Tracker(sc64, fig(sc64, 0)[1], config={field: value})
    msg = str(e.value)
    assert msg.startswith(f"track config {field} = ") and "\n" not in msg, msg
    if isinstance(value, float) and field != "clip":
        assert c_verdict(sc64, {field: value}) != tr.OK  # the C refuses it too


def test_bad_config_names_unknown_fields_and_float_overflow(scenes, sc64):
    with pytest.raises(ValueError, match="no field 'alfa'"):
        contactgen.Tracker(sc64, fig(sc64, 0)[1], config={"alfa": 0.1})
    with pytest.raises(TypeError, match="config"):
        contactgen.Tracker(sc64, fig(sc64, 0)[1], config=0.1)
    sc32 = scenes["paper_pr_f32"]
    with pytest.raises(ValueError, match=r"^track config track_tol = 1e\+39: not finite in float$"):
        contactgen.TrackConfig(track_tol=1e39).resolve(sc32)
    contactgen.TrackConfig(track_tol=1e39).resolve(sc64)  # finite in double
    # latency_max above latency in double, equal to it in float
    with pytest.raises(ValueError, match=r"^track config latency_max = .*must be > latency \(latency = "):
        contactgen.TrackConfig(latency=0.1, latency_max=0.1 + 1e-12).resolve(sc32)


NEAR = [0.0, 1e-4, 1e-3, 2e-3, 0.01, 0.05, 0.1, 0.5, 1.0, 1.5, 2.0, 3.8, 4.0, -1e-3, -1.0, math.nan, math.inf]
# one to three fields changed (the others the defaults, valid): the boundaries of every rule are reached
CONFIGS = st.dictionaries(
    st.sampled_from(tr.default_config_fields()), st.one_of(st.sampled_from(NEAR), st.floats(-2.0, 5.0)), max_size=3
)


@pytest.mark.parametrize("name", ["paper_pr", "paper_pr_f32"])
@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fields=CONFIGS, clip=st.sampled_from([None, True, False, 0, 1, 2, -1]))
def test_config_rules_are_the_cs(scenes, name, fields, clip):
    sc = scenes[name]
    fields = dict(fields, clip=clip)
    try:
        contactgen.TrackConfig(**fields).resolve(sc)
        ok, msg = True, ""
    except ValueError as e:
        ok, msg = False, str(e)
    assert ok == (c_verdict(sc, fields) == tr.OK), (fields, msg)
    if not ok:
        assert re.match(r"track config (\w+) = ", msg).group(1) in tr.default_config_fields() + ("clip",), msg


EDGES = [
    (dict(dt_max=1e-3), True),
    (dict(rate_min=0.0), True),
    (dict(rate_min=1.0, rate_max=1.0), True),
    (dict(speed_floor=0.0, bounds_tol=0.0, latency=0.0), True),
    (dict(alpha=1.0, beta=0.0), True),
    (dict(gamma=0.0), True),
    (dict(gamma=1.0), True),
    (dict(alpha=1.0, beta=2.0), False),
    (dict(alpha=0.5, beta=2.9999), True),
    (dict(latency=0.05, latency_max=0.05), False),
    (dict(dt_max=0.999e-3), False),
    (dict(rate_max=0.9999), False),
]


@pytest.mark.parametrize("name", ["paper_pr", "paper_pr_f32"])
@pytest.mark.parametrize("fields,valid", EDGES)
def test_config_rules_at_their_edges(scenes, name, fields, valid):
    sc = scenes[name]
    assert (c_verdict(sc, fields) == tr.OK) == valid
    if valid:
        contactgen.TrackConfig(**fields).resolve(sc)
    else:
        with pytest.raises(ValueError, match=r"^track config \w+ = .*must be"):
            contactgen.TrackConfig(**fields).resolve(sc)


# ------------------------------------------------------------------ bad measurements, knots, parameters
def _warm(sc64, n=300):
    c, plan = fig(sc64, 0)
    tk = contactgen.Tracker(sc64, plan, params=c.params)
    K = tk.knots
    for k in range(n):
        t = k * 1e-3
        assert tk.tick(tr.plan_eval(K, 0.95 * (t - 2e-3), np.float64)[0], t - 2e-3, t).ok
    return tk, n * 1e-3


WHY = [
    "is not after the last tick's",
    "is not after the last tick's",
    "is above dt_max",
    "is after now",
    "is before the last measurement's",
    "is before the last measurement's",
    "less than period / 16",
    "now = nan is not finite in double",
    "t_meas = inf is not finite in double",
]


@pytest.mark.parametrize("bad,why", [(b, w) for (b, _), w in zip(tct.BAD_TICKS, WHY)])
def test_bad_tick_is_the_named_hold(sc64, bad, why):
    want = dict(tct.BAD_TICKS)[bad]
    tk, N = _warm(sc64)
    q_last = tk._q[0].copy()
    s, t, now = bad
    r = tk.tick(s, N + t, N + now)
    assert r.status == want and r.status_name == tr_name(want) and r.flag_names == ("HOLD",)
    assert why in r.error and "safe hold" in r.error and "\n" not in r.error, r.error
    assert np.array_equal(r.q_r, q_last) and not r.q_r_dot.any() and not r.q_r_ddot.any()
    with pytest.raises(contactgen.StatusError, match=re.escape(why)) as e:
        tk.tick(s, N + t, N + now, check=True)
    assert e.value.status == want and e.value.result.flag_names == ("HOLD",)


def tr_name(st):
    return {tr.BAD_ARG: "BAD_ARG", tr.NONFINITE: "NONFINITE"}[st]


def test_bad_measurement_values_are_named(scenes, sc64):
    tk, N = _warm(sc64, 50)
    r = tk.tick(math.nan, N - 2e-3, N)
    assert r.status == tr.NONFINITE and r.error.startswith("s_meas = nan is not finite") and r.has("HOLD")
    r = tk.tick(0.8, N - 1e-3, N + 1e-3, sd_meas=math.inf)
    assert r.status == tr.NONFINITE and r.error.startswith("sd_meas = inf is not finite")
    fresh = contactgen.Tracker(sc64, fig(sc64, 0)[1])
    assert "too old" in fresh.tick(0.7, -0.2, 0.0).error
    for kw, bad in (("s_meas", "0.7"), ("t_meas", None), ("sd_meas", "fast")):
        args = {**dict(s_meas=0.7, t_meas=N, now=N + 5e-3), kw: bad}
        with pytest.raises(TypeError, match=rf"^{kw} .*: not a real number$"):
            tk.tick(**args)
    sc32 = scenes["paper_pr_f32"]
    t32 = contactgen.Tracker(sc32, fig(sc32, 0)[1])
    r = t32.tick(1e39, 0.0, 0.0)
    assert r.status == tr.NONFINITE and r.error.startswith("s_meas = 1e+39 is not finite in float")
    with pytest.raises(ValueError, match=r"^run: t_meas has shape \(3,\)"):
        tk.run(np.zeros(4), np.zeros(4), np.zeros(3))


def test_bad_knots_and_params_are_named(sc64):
    c, plan = fig(sc64, 0)
    K = contactgen.Tracker(sc64, plan).knots
    bad = K.copy()
    bad[5, 2] = math.nan
    with pytest.raises(contactgen.StatusError, match=r"NONFINITE.*knot 5 \(") as e:
        contactgen.Tracker(sc64, bad)
    assert e.value.index == 5
    bad = K.copy()
    bad[7, 0] = bad[6, 0] - 1e-3
    with pytest.raises(contactgen.StatusError, match=r"BAD_ARG.*knot 7's time"):
        contactgen.Tracker(sc64, bad)
    with pytest.raises(contactgen.StatusError, match="1 knots"):
        contactgen.Tracker(sc64, K[:1])
    with pytest.raises(ValueError, match=r"not \(n, 4\)"):
        contactgen.Tracker(sc64, K[:, :3])
    with pytest.raises(contactgen.StatusError) as e:
        contactgen.Tracker(sc64, plan, params={"m": -1.0})
    assert e.value.field == "m"
    with pytest.raises(ValueError, match="mode 'fast'"):
        contactgen.Tracker(sc64, plan, mode="fast")
    failed = sc64.plan(c.start, (c.goal[0], 50.0), params=c.params, check=False)
    assert not failed.ok
    with pytest.raises(ValueError, match=r"^plan: .*nothing to track$"):
        contactgen.Tracker(sc64, failed)


# ------------------------------------------------------------------ 4. no route from a world
def test_inputs_are_the_measurements_only():
    """By construction: the world can reach a tracker only through its constructor (scene, plan,
    nominal params, mode, config) and the measurements of tick / run."""
    sig = {
        f: list(inspect.signature(getattr(contactgen.Tracker, f)).parameters)[1:]
        for f in ("__init__", "tick", "run", "reset")
    }
    assert sig == {
        "__init__": ["scene", "plan", "params", "mode", "config"],
        "tick": ["s_meas", "t_meas", "now", "sd_meas", "check"],
        "run": ["times", "s_meas", "t_meas", "sd_meas", "check"],
        "reset": [],
    }


def test_params_are_a_copy_and_contexts_its_own(sc64):
    c, plan = fig(sc64, 0)
    nominal = sc64.params(**sc64.param_dict(c.params))
    tk = contactgen.Tracker(sc64, plan, params=nominal)
    ffi = sc64.ffi
    addr = lambda x: int(ffi.cast("uintptr_t", x))  # noqa: E731
    assert addr(tk._cctx.pp) == addr(tk._bctx.pp) == addr(tk._pp) and addr(tk._p) != addr(nominal)
    assert addr(tk._ts.cctx) == addr(tk._cctx) and addr(tk._ts.bctx) == addr(tk._bctx)
    assert all(v is not nominal and v is not plan for v in vars(tk).values())
    before = contactgen.Tracker(sc64, plan, params=nominal)
    nominal.m *= 3.0  # a "world" changed in the struct the tracker was given
    nominal.alpha += 0.1
    assert tk.params == before.params == sc64.param_dict(c.params)
    K = tk.knots
    for k in range(400):
        t = k * 1e-3
        s = tr.plan_eval(K, 0.9 * t, np.float64)[0]
        a, b = tk.tick(s, t, t), before.tick(s, t, t)
        assert a[:-4] == b[:-4] and np.array_equal(a.q_r, b.q_r), k


def test_two_trackers_do_not_leak(sc64):
    """Two rollouts interleaved (two worlds, two trackers) equal the same rollouts run alone."""
    c, plan = fig(sc64, 0)
    K = contactgen.Tracker(sc64, plan).knots
    worlds = (0.9, 1.1)

    def meas(scale, k):
        t = k * 1e-3
        return tr.plan_eval(K, math.sqrt(scale) * t, np.float64)[0], t, t

    alone = []
    for w in worlds:
        tk = contactgen.Tracker(sc64, plan, params=c.params)
        alone.append([tk.tick(*meas(w, k)) for k in range(500)])
    a, b = (contactgen.Tracker(sc64, plan, params=c.params) for _ in worlds)
    for k in range(500):
        ra, rb = a.tick(*meas(worlds[0], k)), b.tick(*meas(worlds[1], k))
        for r, ref in ((ra, alone[0][k]), (rb, alone[1][k])):
            assert r[:-4] == ref[:-4] and np.array_equal(r.q_r, ref.q_r), k
    assert alone[0][-1].tau != alone[1][-1].tau  # the worlds differ, so a leak would show


def test_reset_starts_again(sc64):
    c, plan = fig(sc64, 1)
    tk = contactgen.Tracker(sc64, plan, params=c.params)
    K = tk.knots
    seq = [(tr.plan_eval(K, 0.97 * k * 1e-3, np.float64)[0], k * 1e-3, k * 1e-3) for k in range(300)]
    first = [tk.tick(*m) for m in seq]
    tk.reset()
    again = [tk.tick(*m) for m in seq]
    assert all(x[:-4] == y[:-4] and np.array_equal(x.q_r, y.q_r) for x, y in zip(first, again))


# ------------------------------------------------------------------ 5. the documentation's example
def test_docs_example_runs(monkeypatch, capsys):
    text = (ROOT / "docs" / "tracking.md").read_text()
    sec = text[text.index("## From Python") :]
    code = re.search(r"```python\n(.*?)```", sec, re.S).group(1)
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("CONTACTGEN_CACHE", str(ROOT / "build" / "tests"))
    exec(compile(code, "docs/tracking.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("done at ") and out[1].startswith("BAD_ARG ('HOLD',) t_meas = "), out
