"""runtime/cc_track.{h,c}, the tracking controller (docs/tracking.md), through cffi.

1. against tests/track_ref.py, a NumPy reimplementation of the documented equations in the
   build's own precision, fed the same measurement sequences: 1e-12 (double), 1e-5 (float);
2. in the loop with a world whose s'' is the plan's scaled by 0.9 or 1.1 (its exact solution
   s_plan(sqrt(scale) t)), 2 ms latency, 1 mrad noise (seeded): the tracking error stays
   bounded and the plan completes; the open-loop clock (rate fixed at 1) drifts past the bound;
3. bad inputs give their statuses and the safe hold;
4. the float build agrees with the double build within the float rounding of the plan clock.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import track_ref as tr

ROOT = Path(__file__).resolve().parent.parent
F = tr.FLAGS


@pytest.fixture(scope="module")
def sc64():
    return tr.load("paper_pr", ROOT)


@pytest.fixture(scope="module")
def sc32():
    return tr.load("paper_pr_f32", ROOT)


@pytest.fixture(scope="module")
def fig3(sc64):
    return tr.plan_fig(sc64, 0)[0]


@pytest.fixture(scope="module")
def fig4(sc64):
    return tr.plan_fig(sc64, 1)[0]


def world_s(K, t, scale):
    """The world that runs the plan with s'' scaled by `scale`: s_plan(sqrt(scale) t) solves
    s'' = scale a(s) exactly for the plan's own s''(s) = a(s)."""
    return tr.plan_eval(K, min(math.sqrt(scale) * max(t, 0.0), K[-1, 0]), np.float64)[0]


def sequences(K, seed, scale=0.93, n=2400, P=1e-3, latency=2e-3, with_sd=False):
    """Measurement sequences (s, t_meas, now, sd): a slower or faster world with noise; every
    7th tick repeats the last timestamp (no new measurement), now jitters by up to 0.1 ms."""
    rng = np.random.default_rng(seed)
    out, t_last = [], None
    for k in range(n):
        now = k * P + 1e-4 * rng.random()
        t = now - latency
        if k % 7 == 6 and t_last is not None:
            t = t_last
        s = world_s(K, t, scale) + 1e-3 * rng.standard_normal()
        sd = None
        if with_sd:
            h = 1e-6
            sd = (world_s(K, t + h, scale) - world_s(K, t - h, scale)) / (2 * h) + 0.01 * rng.standard_normal()
        out.append((s, t, now, sd))
        t_last = t
    return out


def close(a, b, tol):
    a, b = np.asarray(a, float), np.asarray(b, float)
    same = (a == b) | (np.abs(a - b) <= tol * (1.0 + np.abs(b)))
    return bool(np.all(same))


def replay(sc, K, seq, cfg=None, mode="consistent"):
    """Both controllers over one sequence: [(status, C out, reference out)]."""
    c = sc.case(0)
    ct = tr.CTrack(sc, K, c.params, mode=mode, **(cfg or {}))
    assert ct.init_status == tr.OK
    ref = tr.RefTrack(sc, K, c.params, mode, {k: float(getattr(ct.cfg, k)) for k in tr.default_config(sc)})
    rows = []
    for s, t, now, sd in seq:
        st, o = ct.tick(s, t, now, sd)
        rst, ro = ref.tick(s, t, now, sd)
        assert st == rst
        rows.append((st, o, ro))
        if o["flags"] & F["DONE"]:
            break
    return rows


@pytest.mark.parametrize("prec,tol", [("paper_pr", 1e-12), ("paper_pr_f32", 1e-5)])
@pytest.mark.parametrize(
    "scale,with_sd,seed,clip", [(0.93, False, 1, 1), (1.08, False, 2, 1), (0.93, True, 3, 1), (1.08, False, 2, 0)]
)
def test_matches_reference(request, sc64, fig3, prec, tol, scale, with_sd, seed, clip):
    sc = request.getfixturevalue("sc32" if prec.endswith("f32") else "sc64")
    K = fig3.astype(sc.dtype)
    rows = replay(sc, K, sequences(fig3, seed, scale, with_sd=with_sd), dict(clip=clip))
    seen = 0
    for i, (st, o, ro) in enumerate(rows):
        assert st == tr.OK, i
        assert o["flags"] == ro["flags"], (i, o["flags"], ro["flags"])
        for f in tr.FIELDS + ("q", "dq", "ddq"):
            assert close(o[f], ro[f], tol), (i, f, o[f], ro[f])
        seen |= o["flags"]
    assert rows[-1][1]["flags"] & F["DONE"]
    # the sequences exercise the branches: no new measurement, the rate law's clip, the end
    assert seen & F["NO_MEAS"] and seen & F["RATE_SAT"] and seen & F["DONE"]
    assert bool(seen & F["CLIPPED"]) == bool(clip) and seen & F["BOUNDS"]


def test_matches_reference_fig4_retreat(sc64, fig4):
    """fig4 (consistent) moves backward first (s_dot < 0) and brakes to rest: the lead's sign."""
    rows = replay(sc64, fig4, sequences(fig4, 4, 0.95, n=3000))
    for i, (st, o, ro) in enumerate(rows):
        assert st == tr.OK and o["flags"] == ro["flags"], i
        for f in tr.FIELDS + ("q", "dq", "ddq"):
            assert close(o[f], ro[f], 1e-12), (i, f)
    assert any(o["sd"] < 0 for _, o, _ in rows) and rows[-1][1]["flags"] & F["DONE"]


def run_world(sc, K, scale, closed, seed=7, latency=2e-3, noise=1e-3, P=1e-3, clip=1):
    """The C controller against the scaled world; returns (max |s_world - s_cmd| before the
    end, time of DONE or None, OR of the flags)."""
    cfg = dict(clip=clip) if closed else dict(rate_min=1.0, rate_max=1.0, clip=0)
    ct = tr.CTrack(sc, K, sc.case(0).params, **cfg)
    assert ct.init_status == tr.OK
    rng = np.random.default_rng(seed)
    err, flags, T = 0.0, 0, K[-1, 0]
    for k in range(int(3 * T / P)):
        t = k * P
        st, o = ct.tick(world_s(K, t - latency, scale) + noise * rng.standard_normal(), t - latency, t)
        assert st == tr.OK, (k, st)
        flags |= o["flags"]
        if o["flags"] & F["DONE"]:
            return err, t, flags
        err = max(err, abs(world_s(K, t, scale) - o["s"]))
    return err, None, flags


BOUND = 0.01  # rad: the tracking error the closed loop keeps (measured 5.8 mrad at both scales)
# and the open loop exceeds twice over (measured 27 and 25 mrad)


@pytest.mark.parametrize("scale,clip", [(0.9, 1), (1.1, 1), (0.9, 0), (1.1, 0)])
def test_closed_loop_tracks_scaled_world(sc64, fig3, scale, clip):
    """With clip, the 1.1 world accelerates beyond the admissible s'' of the plan's
    acceleration arcs: the clipped clock cannot keep up there (measured 14 mrad), so its bound
    is twice the other cases' (still below the open loop's, test_open_loop_drifts)."""
    err, t_done, flags = run_world(sc64, fig3, scale, closed=True, clip=clip)
    T_world = fig3[-1, 0] / math.sqrt(scale)  # when the world reaches the goal
    assert t_done is not None and abs(t_done - T_world) < 0.05 * T_world, (t_done, T_world)
    assert err < (2 * BOUND if clip and scale > 1 else BOUND), err
    assert bool(flags & F["CLIPPED"]) == bool(clip)
    assert not flags & (F["OFF_PLAN"] | F["HOLD"] | F["BOUNDS_ERR"])


@pytest.mark.parametrize("scale", [0.9, 1.1])
def test_open_loop_drifts(sc64, fig3, scale):
    """The negative control: the same controller with its clock fixed at rate 1."""
    err, t_done, _ = run_world(sc64, fig3, scale, closed=False)
    assert t_done == pytest.approx(fig3[-1, 0], abs=2e-3)
    assert err > 2 * BOUND, err


@pytest.mark.parametrize("clip", [0, 1])
def test_flags_bounds_and_off_plan(sc64, fig3, clip):
    """A world 1.5 times faster: the clock runs at up to rate_max, the commanded s'' leaves the
    admissible set (checked here against the scene's bounds) or, with clip, is clipped into it,
    and the object leaves the plan."""
    c = sc64.case(0)
    ct = tr.CTrack(sc64, fig3, c.params, track_tol=0.01, clip=clip)
    hits = {"BOUNDS": 0, "OFF_PLAN": 0, "CLIPPED": 0, "MVC": 0}
    for k in range(1500):
        t = k * 1e-3
        st, o = ct.tick(world_s(fig3, t, 2.25), t, t)
        assert st == tr.OK
        b = sc64.bounds(o["s"], o["sd"], params=c.params, check=False)
        n = int(b.n)
        inside = any(b.lo[i] <= o["sdd"] <= b.hi[i] for i in range(n))
        assert bool(o["flags"] & (F["BOUNDS"] | F["MVC"])) == (not inside), k
        if n:
            ex = min(max(b.lo[i] - o["sdd"], o["sdd"] - b.hi[i], 0.0) for i in range(n))
            assert o["bounds_excess"] == pytest.approx(ex, abs=1e-12)
        assert bool(o["flags"] & F["OFF_PLAN"]) == (abs(o["track_err"]) > 0.01)
        for name in hits:
            hits[name] += bool(o["flags"] & F[name])
        if o["flags"] & F["DONE"]:
            break
    assert hits["OFF_PLAN"] > 0 and hits["BOUNDS"] + hits["MVC"] > 0, hits
    assert (hits["CLIPPED"] > 0) == bool(clip), hits


def test_done_gives_goal_command(sc64, fig3):
    c = sc64.case(0)
    ct = tr.CTrack(sc64, fig3, c.params)
    for k in range(4000):
        st, o = ct.tick(world_s(fig3, k * 1e-3, 1.0), k * 1e-3, k * 1e-3)
        if o["flags"] & F["DONE"]:
            break
    assert st == tr.OK and o["flags"] & F["DONE"]
    q = sc64.controls(fig3[-1, 1], fig3[-1, 2], 0.0, params=c.params)
    assert o["s"] == fig3[-1, 1] and o["sdd"] == 0.0 and o["tau"] == fig3[-1, 0]
    assert np.array_equal(o["q"], q.q_r if hasattr(q, "q_r") else q[0])
    st, o2 = ct.tick(fig3[-1, 1], (k + 1) * 1e-3, (k + 1) * 1e-3)
    assert st == tr.OK and o2["flags"] & F["DONE"] and o2["tau"] == fig3[-1, 0]


# ------------------------------------------------------------------ bad inputs
def test_config_default_and_check(sc64):
    ffi, lib = sc64.ffi, sc64.lib
    cfg = ffi.new("cc_track_config *")
    assert lib.cc_track_config_default(cfg, 1e-3) == tr.OK and lib.cc_track_config_check(cfg) == tr.OK
    assert lib.cc_track_config_default(cfg, math.nan) == tr.NONFINITE and cfg.period == 1e-3
    assert lib.cc_track_config_default(cfg, 0.0) == tr.BAD_ARG and cfg.period == 1e-3
    assert lib.cc_track_config_default(ffi.NULL, 1e-3) == tr.BAD_ARG
    assert lib.cc_track_config_check(ffi.NULL) == tr.BAD_ARG


BAD_FIELDS = [
    ("period", 0.0),
    ("period", -1e-3),
    ("dt_max", 0.5e-3),
    ("time_constant", 0.0),
    ("rate_min", -0.1),
    ("rate_min", 1.1),
    ("rate_max", 0.9),
    ("rate_slew", 0.0),
    ("speed_floor", -1.0),
    ("alpha", 0.0),
    ("alpha", 1.1),
    ("beta", -0.1),
    ("beta", 3.8),
    ("gamma", -0.1),
    ("gamma", 1.1),
    ("latency", -1e-3),
    ("latency_max", 0.0),
    ("track_tol", 0.0),
    ("bounds_tol", -1.0),
]


@pytest.mark.parametrize(
    "field,value", BAD_FIELDS + [(f, v) for f in tr.default_config_fields() for v in (math.nan, math.inf)]
)
def test_bad_config(sc64, fig3, field, value):
    ct = tr.CTrack(sc64, fig3, sc64.case(0).params, init=False, **{field: value})
    want = tr.NONFINITE if not math.isfinite(value) else tr.BAD_ARG
    assert sc64.lib.cc_track_config_check(ct.cfg) == want
    assert ct.init() == want


def test_bad_init(sc64, fig3):
    p = sc64.case(0).params
    assert tr.CTrack(sc64, fig3, p).init_status == tr.OK
    assert tr.CTrack(sc64, fig3, p, init=False).init(n=1) == tr.BAD_ARG
    K = fig3.copy()
    K[5, 1] = math.nan
    assert tr.CTrack(sc64, K, p).init_status == tr.NONFINITE
    K = fig3.copy()
    K[5, 0] = K[4, 0] - 1e-3
    assert tr.CTrack(sc64, K, p).init_status == tr.BAD_ARG
    K = fig3.copy()
    K[:, 0] = 0.0
    assert tr.CTrack(sc64, K, p).init_status == tr.BAD_ARG
    for nq in (0, 17):
        assert tr.CTrack(sc64, fig3, p, nq_r=nq).init_status == tr.BAD_ARG
    # the scene's controls adaptor refuses another joint count: its status passes through
    assert tr.CTrack(sc64, fig3, p, nq_r=3).init_status == tr.BAD_ARG
    ct = tr.CTrack(sc64, fig3, p, init=False)
    lib, ffi = sc64.lib, sc64.ffi
    assert (
        lib.cc_track_init(ct.ts, ct.cfg, ct.knots, len(fig3), ffi.NULL, ct.ctx, sc64.fn("cc_controls"), ct.ctx, 2)
        == tr.BAD_ARG
    )
    assert (
        lib.cc_track_init(
            ffi.NULL, ct.cfg, ct.knots, len(fig3), sc64.fn("cc_bounds"), ct.ctx, sc64.fn("cc_controls"), ct.ctx, 2
        )
        == tr.BAD_ARG
    )


def test_uninitialised_state(sc64, fig3):
    ct = tr.CTrack(sc64, fig3, sc64.case(0).params, init=False)
    st, o = ct.tick(0.7, 0.0, 0.0)
    assert st == tr.BAD_ARG and o["flags"] == F["HOLD"] and not o["q"].any()
    assert sc64.lib.cc_track_tick(ct.ts, ct.m, 0.0, sc64.ffi.NULL) == tr.BAD_ARG


def _twins(sc64, fig3, n=300):
    """Two controllers fed the same good ticks; the first also gets the bad ones."""
    p = sc64.case(0).params
    a, b = tr.CTrack(sc64, fig3, p), tr.CTrack(sc64, fig3, p)
    for k in range(n):
        t = k * 1e-3
        m = (world_s(fig3, t - 2e-3, 0.95), t - 2e-3, t)
        assert a.tick(*m)[0] == b.tick(*m)[0] == tr.OK
    return a, b, n * 1e-3


BAD_TICKS = [  # (s, t_meas, now) relative to the next tick's now N: status
    ((0.9, -2e-3, -2e-3), tr.BAD_ARG),  # now goes backward
    ((0.9, -2e-3, -1e-3), tr.BAD_ARG),  # now equals the last tick's
    ((0.9, 0.5, 0.5), tr.BAD_ARG),  # dt = 0.5 s > dt_max
    ((0.9, 1e-3, 0.0), tr.BAD_ARG),  # measured after now
    ((0.9, -5e-3, 0.0), tr.BAD_ARG),  # measured before the last measurement
    ((0.9, -2e-1, 0.0), tr.BAD_ARG),  # older than latency_max
    ((0.9, -3e-3 + 1e-3 / 32, 0.0), tr.BAD_ARG),  # 1/32 period after the last measurement
    ((0.9, -2e-3, math.nan), tr.NONFINITE),  # now not finite
    ((0.9, math.inf, 0.0), tr.NONFINITE),  # timestamp not finite
]


@pytest.mark.parametrize("bad,want", BAD_TICKS)
def test_bad_tick_leaves_state(sc64, fig3, bad, want):
    a, b, N = _twins(sc64, fig3)
    q_last = b.out.qr[0], b.out.qr[1]
    s, t, now = bad
    st, o = a.tick(s, N + t, N + now)
    assert st == want
    assert o["flags"] & F["HOLD"] and tuple(o["q"]) == q_last and not o["dq"].any() and not o["ddq"].any()
    m = (world_s(fig3, N - 2e-3, 0.95), N - 2e-3, N)
    (sa, oa), (sb, ob) = a.tick(*m), b.tick(*m)
    assert sa == sb == tr.OK
    for f in tr.FIELDS + ("q", "dq", "ddq", "flags"):
        assert np.array_equal(oa[f], ob[f]), f


@pytest.mark.parametrize("s,sd", [(math.nan, None), (math.inf, None), (0.9, math.nan), (0.9, -math.inf)])
def test_nonfinite_measurement_holds(sc64, fig3, s, sd):
    a, b, N = _twins(sc64, fig3)
    tau_last, q_last = b.out.tau, (b.out.qr[0], b.out.qr[1])
    st, o = a.tick(s, N - 2e-3, N, sd)
    assert st == tr.NONFINITE and o["flags"] & F["HOLD"]
    assert tuple(o["q"]) == q_last and not o["dq"].any() and o["sd"] == 0.0
    # the plan clock stopped there: the next good tick commands the plan at the same tau
    st, o = a.tick(world_s(fig3, N - 1e-3, 0.95), N - 1e-3, N + 1e-3)
    assert st == tr.OK and o["tau"] == tau_last and not o["flags"] & F["HOLD"]


def test_bounds_callback_error_is_flagged(sc64, fig3):
    ct = tr.CTrack(sc64, fig3, sc64.case(0).params)
    ct.ctx.mode = 7  # an unknown mode: the scene's bounds return BAD_ARG, its controls do not read it
    st, o = ct.tick(0.7, 0.0, 0.0)
    assert st == tr.OK and o["flags"] & F["BOUNDS_ERR"] and o["bounds_status"] == tr.BAD_ARG


# ------------------------------------------------------------------ float against double
def test_float_build_agrees_with_double(sc64, sc32, fig3):
    """Error propagation from the float rounding u = 2^-24 of s (|s| < 2, a few operations:
    ds <= 8 u 2) through the rate law (|s_dot| >= speed_floor 0.05, T = 0.05):
    drate <= ds / (0.05 T); ds'' <= 2 ds / (T dt) + 2 rate_max |s''| drate (|s''| <= 20)."""
    u = 2.0**-24
    ds = 8 * u * 2
    drate = ds / (0.05 * 0.05)
    tol = dict(
        s_hat=ds, rate=drate, tau=1.5 * drate, s=2.4 * 1.5 * drate + ds, sdd=2 * ds / (0.05 * 1e-3) + 2 * 2 * 20 * drate
    )
    seq = sequences(fig3, 5, 0.93)
    a = tr.CTrack(sc64, fig3, sc64.case(0).params)
    b = tr.CTrack(sc32, fig3.astype(np.float32), sc32.case(0).params)
    worst = dict.fromkeys(tol, 0.0)
    for s, t, now, _ in seq:
        (sa, oa), (sb, ob) = a.tick(s, t, now), b.tick(s, t, now)
        assert sa == sb == tr.OK
        for f in tol:
            worst[f] = max(worst[f], abs(oa[f] - ob[f]))
        if oa["flags"] & F["DONE"] and ob["flags"] & F["DONE"]:
            break
    assert oa["flags"] & F["DONE"] and ob["flags"] & F["DONE"]
    assert all(worst[f] <= tol[f] for f in tol), (worst, tol)
