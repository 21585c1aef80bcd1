"""Tests of the phase-plane integrator runtime/cc_phase.c.

Analytic toy bounds (tests/integrator_harness.py) against scipy's solve_ivp,
then the generated paper_pr scene (skipped when generated/paper_pr is absent).
Run:  .venv/bin/python -m pytest tests/test_integrator.py -q
"""

import math
import os
import shutil
import subprocess

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from integrator_harness import (
    CC_STATUS,
    POLICY_FIXED,
    POLICY_MAX,
    POLICY_MIN,
    ROOT,
    RUNTIME,
    RUNTIME_SRCS,
    PAPER_DIR,
    SW_ACC_TO_DEC,
    SW_MVC_POINT,
    SW_MVC_TOUCH,
    SW_REST,
    SW_RETREAT_BRAKE,
    get_lib,
    paper_available,
    toppra_duration,
)

ODE = dict(rtol=1e-12, atol=1e-14, method="DOP853", dense_output=True)
STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-Wdouble-promotion", "-Wconversion", "-Wshadow"]


@pytest.fixture(scope="module")
def L():
    return get_lib()


def _order(errs):
    errs = np.asarray(errs)
    return np.log2(errs[:-1] / errs[1:])


def _feasible_knots(L, bounds, arr, tol=1e-7):
    """every knot's sdd lies in the admissible set at that knot (or, at a
    knot that closes a switch, the set at a nearby state)"""
    bad = []
    for t, s, sd, sdd in arr:
        st, iv = bounds(s, sd)
        if st != 0:
            bad.append((t, s, sd, sdd, st))
            continue
        if not any(lo - tol * (1 + abs(lo)) <= sdd <= hi + tol * (1 + abs(hi)) for lo, hi in iv):
            bad.append((t, s, sd, sdd, iv))
    return bad


# ------------------------------------------------------------------ build
@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_runtime_compiles_strict(cc, tmp_path):
    if shutil.which(cc) is None:
        pytest.skip(cc + " not installed")
    for src in RUNTIME_SRCS:
        out = subprocess.run([cc] + STRICT + ["-c", src, "-o", str(tmp_path / "cc.o")], capture_output=True, text=True)
        assert out.returncode == 0, (src, out.stderr)


@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_example_loop_builds_and_runs(cc, tmp_path):
    if shutil.which(cc) is None:
        pytest.skip(cc + " not installed")
    if not paper_available():
        pytest.skip("generated/paper_pr not present")
    exe = str(tmp_path / "loop")
    cmd = (
        [cc]
        + STRICT
        + ["-I", RUNTIME, "-I", PAPER_DIR, os.path.join(RUNTIME, "example_loop.c")]
        + RUNTIME_SRCS
        + [os.path.join(PAPER_DIR, "paper_pr.c"), "-o", exe, "-lm"]
    )
    # the generated file is not ours: only the runtime files must be -Wconversion clean
    cmd = [c for c in cmd if c not in ("-Wconversion", "-Wdouble-promotion", "-Wshadow")]
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    run = subprocess.run([exe], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "fig3" in run.stdout and "duration" in run.stdout


# ------------------------------------------------------- toy: single curves
def _toy_fns(a0, a1, k, b, c):
    A = lambda s: a0 + a1 * np.sin(k * s)
    fmax = lambda t, y: [y[1], A(y[0]) - c * y[1] ** 2]
    fmin_rev = lambda t, y: [-y[1], -(-A(y[0]) + b * y[1] ** 2)]
    return A, fmax, fmin_rev


def test_rk4_forward_order_vs_solve_ivp(L):
    a0, a1, k, b, c = 1.0, 0.5, 3.0, 0.5, 1.0
    p = L.toy(0, a0=a0, a1=a1, k=k, b=b, c=c)
    _, fmax, _ = _toy_fns(a0, a1, k, b, c)
    ref = solve_ivp(fmax, [0, 1.0], [0.0, 0.0], **ODE).y[:, -1]
    errs = []
    for dt in (0.1, 0.05, 0.025, 0.0125):
        cfg = L.config(-2, 3, dt)
        st, arr, res = L.integrate(cfg, L.lib.toy_bounds, p, 1, POLICY_MAX, 0.0, 0.0, 1.0)
        assert st == 0
        assert arr[-1, 0] == pytest.approx(1.0, abs=1e-12)
        errs.append(np.max(np.abs(arr[-1, 1:3] - ref)))
    assert np.all(_order(errs) > 3.7), (errs, _order(errs))


def test_rk4_backward_order_vs_solve_ivp(L):
    a0, a1, k, b, c = 1.0, 0.5, 3.0, 0.5, 1.0
    p = L.toy(0, a0=a0, a1=a1, k=k, b=b, c=c)
    _, _, fmin_rev = _toy_fns(a0, a1, k, b, c)
    ref = solve_ivp(fmin_rev, [0, 0.8], [1.0, 0.0], **ODE).y[:, -1]
    errs = []
    for dt in (0.1, 0.05, 0.025, 0.0125):
        cfg = L.config(-2, 3, dt)
        st, arr, res = L.integrate(cfg, L.lib.toy_bounds, p, -1, POLICY_MIN, 1.0, 0.0, 0.8)
        assert st == 0
        errs.append(np.max(np.abs(arr[-1, 1:3] - ref)))
    assert np.all(_order(errs) > 3.7), (errs, _order(errs))


def test_fixed_policy_and_rest_event(L):
    p = L.toy(0, a0=1.0, a1=0.0, b=0.0, c=0.0)  # admissible [-1, 1] everywhere
    cfg = L.config(-2, 3, 0.01)
    st, arr, _ = L.integrate(cfg, L.lib.toy_bounds, p, 1, POLICY_FIXED, 0.0, 0.7, 5.0, sdd_fixed=-0.5)
    # sd = 0.7 - 0.5 t reaches rest at t = 1.4, s = 0.49: located exactly
    assert st == 0
    assert arr[-1, 2] == 0.0
    assert arr[-1, 0] == pytest.approx(1.4, abs=1e-12)
    assert arr[-1, 1] == pytest.approx(0.49, abs=1e-12)
    # a fixed s_ddot outside the set is reported, not integrated
    st, arr, res = L.integrate(cfg, L.lib.toy_bounds, p, 1, POLICY_FIXED, 0.0, 0.0, 1.0, sdd_fixed=2.0)
    assert st == CC_STATUS["INFEASIBLE"]
    assert res.fail_s == 0.0


# -------------------------------------------------- toy: two-curve switching
def _two_curve_reference(a0, a1, k, b, c, s0, sg):
    A = lambda s: a0 + a1 * np.sin(k * s)
    vB = solve_ivp(lambda s, v: [2 * (-A(s) + b * v[0])], [sg, s0 - 0.5], [0.0], **ODE)
    vF = solve_ivp(lambda s, v: [2 * (A(s) - c * v[0])], [s0, sg], [0.0], **ODE)
    s_sw = brentq(lambda s: vF.sol(s)[0] - vB.sol(s)[0], s0 + 1e-3, sg - 1e-3, xtol=1e-15)
    ev = lambda t, y: y[1] - np.sqrt(max(vB.sol(y[0])[0], 0.0))
    ev.terminal, ev.direction = True, 1
    f = solve_ivp(lambda t, y: [y[1], A(y[0]) - c * y[1] ** 2], [0, 20], [s0, 0.0], events=ev, **ODE)
    ev2 = lambda t, y: y[0] - s_sw
    ev2.terminal = True
    g = solve_ivp(lambda t, y: [-y[1], -(-A(y[0]) + b * y[1] ** 2)], [0, 20], [sg, 0.0], events=ev2, **ODE)
    return s_sw, f.t_events[0][0] + g.t_events[0][0]


def test_plan_two_curves_converges_at_order_4(L):
    a0, a1, k, b, c, s0, sg = 1.0, 0.5, 3.0, 0.5, 1.0, 0.0, 1.0
    s_ref, T_ref = _two_curve_reference(a0, a1, k, b, c, s0, sg)
    p = L.toy(0, a0=a0, a1=a1, k=k, b=b, c=c)
    eT, es = [], []
    for dt in (0.16, 0.08, 0.04, 0.02):
        cfg = L.config(-2, 3, dt)
        st, arr, res, _ = L.plan(cfg, L.lib.toy_bounds, p, s0, 0.0, sg, 0.0)
        assert st == 0
        sw = L.switches(res)
        assert [x[0] for x in sw] == [SW_ACC_TO_DEC]
        assert arr[0, 1] == s0 and arr[-1, 1] == sg and arr[-1, 2] == 0.0
        assert np.all(np.diff(arr[:, 0]) >= 0)
        eT.append(abs(res.duration - T_ref))
        es.append(abs(sw[0][2] - s_ref))
    assert eT[-1] < 1e-8 and es[-1] < 1e-8
    assert np.mean(_order(es)) > 3.5, (es, _order(es))
    assert np.mean(_order(eT)) > 3.0, (eT, _order(eT))


def test_plan_knots_are_admissible(L):
    p = L.toy(0)
    cfg = L.config(-2, 3, 0.01)
    st, arr, res, _ = L.plan(cfg, L.lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)
    assert st == 0
    assert not _feasible_knots(L, lambda s, sd: L.toy_bounds(p, s, sd), arr)


# ------------------------------------------------------ toy: MVC (Bobrow)
def test_mvc_switch_points(L):
    a0, a1, k, b, c, s0, sg = 1.0, 0.9, 3.0, 3.0, 0.5, 0.0, 2.5
    p = L.toy(0, a0=a0, a1=a1, k=k, b=b, c=c)
    cfg = L.config(-2, 3, 0.002)
    st, arr, res, _ = L.plan(cfg, L.lib.toy_bounds, p, s0, 0.0, sg, 0.0)
    assert st == 0, L.lib.cc_status_str(st)
    kinds = [x[0] for x in L.switches(res)]
    assert kinds == [SW_MVC_TOUCH, SW_MVC_POINT, SW_ACC_TO_DEC]
    # analytic switch point: on sd^2 = 2a/(b+c) the extremal slope equals the
    # MVC slope where a'(s) = a(s) (b - c)
    A = lambda s: a0 + a1 * math.sin(k * s)
    dA = lambda s: a1 * k * math.cos(k * s)
    s_touch, s_sw = res.sw[0].s, res.sw[1].s
    gfun = lambda s: dA(s) - A(s) * (b - c)
    grid = np.linspace(s_touch, sg, 4000)
    gv = np.array([gfun(s) for s in grid])
    i = np.where((gv[:-1] < 0) & (gv[1:] >= 0))[0][0]
    s_star = brentq(gfun, grid[i], grid[i + 1])
    assert s_sw == pytest.approx(s_star, abs=2e-3)
    assert res.sw[1].sd == pytest.approx(math.sqrt(2 * A(s_sw) / (b + c)), rel=1e-6)
    # nothing above the MVC, every knot admissible
    v_mvc = np.array([2 * A(s) / (b + c) for s in arr[:, 1]])
    assert np.all(arr[:, 2] ** 2 <= v_mvc * (1 + 1e-9))
    assert not _feasible_knots(L, lambda s, sd: L.toy_bounds(p, s, sd), arr, tol=1e-6)
    # duration converges under refinement
    T = []
    for dt in (0.004, 0.002, 0.001):
        st, _, r2, _ = L.plan(L.config(-2, 3, dt), L.lib.toy_bounds, p, s0, 0.0, sg, 0.0)
        assert st == 0
        T.append(r2.duration)
    assert abs(T[2] - T[1]) < abs(T[1] - T[0]) + 1e-9
    assert abs(T[2] - T[1]) < 1e-3 * T[2]


# --------------------------------------------------------- toy: retreat
def test_retreat_backward_then_forward(L):
    # s_ddot in [-10, min(10, 10 (0 - s) + 5 sd^2)]: at rest at s = 0.2 only
    # backward accelerations; forward from rest needs s < 0.
    p = L.toy(1, A=10.0, c1=10.0, s1=0.0, c2=5.0)
    cfg = L.config(-2, 3, 0.005)
    st, arr, res, _ = L.plan(cfg, L.lib.toy_bounds, p, 0.2, 0.0, 0.5, 0.0)
    assert st == 0
    assert res.direct_status == CC_STATUS["STUCK"]
    kinds = [x[0] for x in L.switches(res)]
    assert kinds == [SW_RETREAT_BRAKE, SW_REST, SW_ACC_TO_DEC]
    assert arr[:, 1].min() < 0.0  # went back past s1 = 0
    assert res.sw[1].s < 0.0 and res.sw[1].sd == 0.0
    assert arr[-1, 1] == 0.5 and arr[-1, 2] == 0.0
    assert np.any(arr[:, 2] < 0) and np.any(arr[:, 2] > 0)
    assert not _feasible_knots(L, lambda s, sd: L.toy_bounds(p, s, sd), arr, tol=1e-6)


def test_rest_uses_one_sided_limit_static_equilibrium(L):
    # with {0} admissible exactly at rest (static equilibrium) the set at
    # s_dot = 0 has greatest element 0: "stay".  A curve leaving rest uses
    # the one-sided limit on the side it moves to, so the greedy max policy
    # leaves backward (the forward limit has max < 0), brakes, and the plan
    # reaches the goal after a rest point where a forward start exists.
    p = L.toy(1, A=10.0, c1=10.0, s1=0.0, c2=5.0, static_eq=1)
    sst, iv = L.toy_bounds(p, 0.2, 0.0)
    assert sst == 0 and iv[-1][1] == 0.0
    cfg = L.config(-2, 3, 0.005)
    st, arr, res = L.integrate(cfg, L.lib.toy_bounds, p, 1, POLICY_MAX, 0.2, 0.0, 20.0)
    assert st == 0 and arr[-1, 2] == 0.0 and arr[1, 2] < 0.0  # moved back, came to rest
    st, arr, res, _ = L.plan(cfg, L.lib.toy_bounds, p, 0.2, 0.0, 0.5, 0.0)
    assert st == 0
    assert res.sw[1].s < 0.0 and L.toy_bounds(p, res.sw[1].s, 1e-12)[1][-1][1] > 0
    assert arr[-1, 1] == 0.5


# --------------------------------------------------------- errors
def test_bad_inputs_give_status(L):
    ffi, lib = L.ffi, L.lib
    p = L.toy(0)
    cfg = L.config(-2, 3, 0.01)
    nan = float("nan")
    assert L.plan(cfg, lib.toy_bounds, p, nan, 0.0, 1.0, 0.0)[0] == CC_STATUS["NONFINITE"]
    assert L.plan(cfg, lib.toy_bounds, p, 0.0, 0.0, float("inf"), 0.0)[0] == CC_STATUS["NONFINITE"]
    assert L.plan(cfg, lib.toy_bounds, p, -5.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["DOMAIN"]
    # a goal at the start, or reached moving away from the start (a goal
    # below the start and a start moving backward are planned: test_phase_plane.py)
    assert L.plan(cfg, lib.toy_bounds, p, 1.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["BAD_ARG"]
    assert L.plan(cfg, lib.toy_bounds, p, 0.0, 0.0, 1.0, -0.5)[0] == CC_STATUS["BAD_ARG"]
    assert L.plan(cfg, lib.toy_bounds, p, 1.0, 0.0, 0.0, 0.5)[0] == CC_STATUS["BAD_ARG"]
    assert L.plan(cfg, lib.bad_bounds, p, 0.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["CB_ERROR"]
    assert L.plan(cfg, lib.nan_bounds, p, 0.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["CB_ERROR"]
    bad = L.config(-2, 3, 0.01)
    bad.dt = 0.0
    assert L.plan(bad, lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["BAD_ARG"]
    bad.dt = nan
    assert L.plan(bad, lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["NONFINITE"]
    bad = L.config(-2, 3, 0.01)
    bad.policy = 7
    assert L.plan(bad, lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)[0] == CC_STATUS["BAD_ARG"]
    res = ffi.new("cc_result *")
    tr = ffi.new("cc_knot[]", 100)
    assert lib.cc_plan(ffi.NULL, lib.toy_bounds, p, 0, 0, 1, 0, tr, 100, tr, 100, res) == CC_STATUS["BAD_ARG"]
    assert lib.cc_plan(cfg, ffi.NULL, p, 0, 0, 1, 0, tr, 100, tr, 100, res) == CC_STATUS["BAD_ARG"]
    # too small buffers: a status, not an overrun
    st, _, res, _ = L.plan(cfg, lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0, cap=20, wcap=400)
    assert st == CC_STATUS["MAX_STEPS"]
    # the callback's own statuses pass through: the toy's domain is [-2, 3]
    # but the config's is wider
    wide = L.config(-10, 10, 0.01)
    st, _, res, _ = L.plan(wide, lib.toy_bounds, p, -5.0, 0.0, 1.0, 0.0)
    assert st == CC_STATUS["DOMAIN"] and res.fail_s == -5.0
    # eval / resample argument checks
    out = ffi.new("cc_knot *")
    assert lib.cc_eval(tr, 0, 0.0, out) == CC_STATUS["BAD_ARG"]
    assert lib.cc_eval(ffi.NULL, 3, 0.0, out) == CC_STATUS["BAD_ARG"]


def test_no_trajectory_reports_where(L):
    # goal beyond a point where the set is empty at every speed: a(s) < 0 there
    p = L.toy(0, a0=0.2, a1=1.0, k=3.0, b=1.0, c=1.0)  # a < 0 near s = 1.57
    cfg = L.config(-2, 3, 0.01, allow_retreat=0)
    st, _, res, _ = L.plan(cfg, L.lib.toy_bounds, p, 0.0, 0.0, 2.0, 0.0)
    assert st != 0
    assert math.isfinite(res.fail_s) and math.isfinite(res.fail_sd)
    assert -2 <= res.fail_s <= 3
    assert L.ffi.string(L.lib.cc_status_str(st))


def test_goal_that_cannot_be_approached(L):
    p = L.toy(2, a0=0.5, a1=1.0)  # only positive s_ddot: no braking
    st, _, res, _ = L.plan(L.config(-2, 3, 0.01), L.lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)
    assert st == CC_STATUS["INFEASIBLE"] and res.phase == 1  # CC_PH_GOAL
    assert res.fail_s == 1.0 and res.fail_sd == 0.0


def test_only_forward_constant_interval_is_bang_bang(L):
    p = L.toy(2, a0=-1.0, a1=2.0)
    st, arr, res, _ = L.plan(L.config(-2, 3, 0.01), L.lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)
    assert st == 0
    # accelerate at 2, brake at -1: s_sw = 1/3, T = sqrt(2/3 / 2) + sqrt(2 * 2/3)
    assert res.sw[0].s == pytest.approx(1.0 / 3.0, abs=1e-12)
    assert res.duration == pytest.approx(math.sqrt(1.0 / 3.0) + math.sqrt(4.0 / 3.0), abs=1e-12)


# --------------------------------------------------------- resampling
def test_resample_and_controls(L):
    p = L.toy(0)
    cfg = L.config(-2, 3, 0.01)
    st, arr, res, traj = L.plan(cfg, L.lib.toy_bounds, p, 0.0, 0.0, 1.0, 0.0)
    assert st == 0
    period = 1e-3
    st, S, Q = L.resample(traj, res.n_knots, period, L.lib.toy_controls, p, 1)
    assert st == 0
    n = S.shape[0]
    assert n == math.floor(res.duration / period) + 2  # grid + the end point
    assert S[-1, 0] == res.duration
    assert np.allclose(np.diff(S[:-1, 0]), period)
    assert S[0, 1] == 0.0 and S[-1, 1] == pytest.approx(1.0, abs=1e-12) and S[-1, 2] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(Q[:, 0, 0], S[:, 1]) and np.allclose(Q[:, 0, 1], S[:, 2])
    # interpolated samples agree with the dense reference (Hermite, order 4)
    s_ref, T_ref = _two_curve_reference(1.0, 0.5, 3.0, 0.5, 1.0, 0.0, 1.0)
    assert res.duration == pytest.approx(T_ref, abs=1e-9)
    # s_ddot: bang-bang with a single switch
    i = np.argmax(S[:, 3] < 0)
    assert np.all(S[:i, 3] > 0) and np.all(S[i:, 3] < 0)
    # too small a buffer
    st, _, _ = L.resample(traj, res.n_knots, period, cap=10)
    assert st == CC_STATUS["MAX_STEPS"]


# ============================================================ paper scene
# Expected values below come from the scene (the bounds, the LP reference,
# the paper's formula for theta_crit, solve_ivp, toppra), never from a
# previous run of the integrator.
paper = pytest.mark.skipif(not paper_available(), reason="generated/paper_pr not present")
MODES = {"paper": 0, "consistent": 1}
MODE_IDS = list(MODES)


def _paper_plan(L, case, mode, dt=1e-3, h=None, s_start=None, **kw):
    c = L.paper_case(case, MODES[mode])
    if h is not None:
        c["p"].h = h * c["p"].l
    cfg = L.config(c["s_min"], c["s_max"], dt, **kw)
    s0 = c["start"][0] if s_start is None else s_start
    st, arr, res, traj = L.plan(cfg, L.lib.pp_bounds, c["ctx"], s0, c["start"][1], c["goal"][0], c["goal"][1])
    return c, st, arr, res, traj


def _theta_crit(p):
    """Sec. VI-C: the left edge of C's friction cone passes through A."""
    return math.asin(p.d / (p.h + 2 * p.w * math.tan(p.alpha)))


def _upper_at_rest(L, c, s, side=1e-12):
    """greatest admissible s'' at rest, as the limit s_dot -> 0+ (moving forward)"""
    st, iv = L.paper_bounds(c, s, side)
    return iv[-1][1] if st == 0 else -math.inf


@paper
@pytest.mark.parametrize("mode", MODE_IDS)
def test_fig3_forward_directly(L, mode):
    """Fig 3 (h = 0.3 l, from rest at 0.7): accelerate at the greatest
    admissible s'' (here Theta: the contact rows do not bind at the start),
    switch once onto the goal curve, reach pi/2 at rest; never backward."""
    c, st, arr, res, traj = _paper_plan(L, 0, mode)
    assert st == 0, (L.ffi.string(L.lib.cc_status_str(st)), res.phase, res.fail_s, res.fail_sd)
    assert res.direct_status == 0
    assert arr[:, 1].min() >= c["start"][0] - 1e-12 and np.all(arr[:, 2] >= 0)
    assert arr[0, 1] == c["start"][0] and arr[-1, 1] == c["goal"][0] and arr[-1, 2] == 0.0
    assert [x[0] for x in L.switches(res)] == [SW_ACC_TO_DEC]
    st0, iv0 = L.paper_bounds(c, c["start"][0], 0.0)
    assert st0 == 0 and iv0[-1][1] > 0, iv0  # a forward start exists (paper: [-20, 20])
    assert not _feasible_knots(L, lambda s, sd: L.paper_bounds(c, s, sd), arr[arr[:, 2] > 0], tol=1e-6)


@paper
def test_fig3_consistent_mode_uses_the_forward_limit_at_the_goal(L):
    """At the goal (pi/2 at rest) the consistent mode's set at s_dot = 0 is the
    union over forward/backward/static motion, whose least element is 0: a
    curve cannot leave backward in time from there.  The curve arriving with
    s_dot > 0 uses the limit s_dot -> 0+, which equals the paper mode's set."""
    cp = L.paper_case(0, MODES["paper"])
    cc = L.paper_case(0, MODES["consistent"])
    g = cc["goal"][0]
    _, iv_rest = L.paper_bounds(cc, g, 0.0)
    _, iv_plus = L.paper_bounds(cc, g, 1e-9)
    _, iv_paper = L.paper_bounds(cp, g, 0.0)
    assert iv_rest[0][0] >= 0.0 > iv_plus[0][0]
    assert iv_plus[0][0] == pytest.approx(iv_paper[0][0], abs=1e-6)
    _, st_p, _, res_p, _ = _paper_plan(L, 0, "paper")
    _, st_c, _, res_c, _ = _paper_plan(L, 0, "consistent")
    assert st_p == st_c == 0
    assert res_c.duration == pytest.approx(res_p.duration, rel=1e-9)
    # a tiny one-sided offset: the result does not depend on it
    _, st_e, _, res_e, _ = _paper_plan(L, 0, "consistent", rest_eps=1e-7)
    assert st_e == 0 and res_e.duration == pytest.approx(res_c.duration, rel=1e-6)


IVP = dict(rtol=1e-12, atol=1e-12, method="DOP853", dense_output=True, max_step=0.01)
LAYER = 1e-10  # keep s this far from theta_crit on the piece's side


def _theta_crit_or_none(p):
    x = p.d / (p.h + 2 * p.w * math.tan(p.alpha))
    return math.asin(x) if 0 < x < 1 else None


class _PolicyRef:
    """max / min admissible s'' from the C bounds (via cffi), a solve_ivp
    segment integrator with terminal events at rest, at meeting another curve,
    at the jump of the bounds at theta_crit (the integration restarts there,
    with the bounds evaluated on the far side), and at t_end."""

    def __init__(self, L, c):
        self.L, self.c = L, c
        self.tc = _theta_crit_or_none(c["p"])
        self.nfev = 0

    def policy(self, pol, s, sd, side, piece):
        if self.tc is not None and piece != 0:
            s = max(s, self.tc + LAYER) if piece > 0 else min(s, self.tc - LAYER)
        if sd == 0.0:
            sd = side * 1e-9
        # stages of a step that ends past the goal: stay in the domain (the
        # step that holds the event is then rejected or refined by DOP853)
        s = min(max(s, self.c["s_min"]), self.c["s_max"])
        st, iv = self.L.paper_bounds(self.c, s, sd)
        self.nfev += 1
        if st != 0:
            raise FloatingPointError("bounds status %d at (%r, %r)" % (st, s, sd))
        return iv[-1][1] if pol == "max" else iv[0][0]

    def segment(self, pol, direction, s0, sd0, side0, t_end=50.0, rest=False, meet=None, s_stop=None):
        """integrate in time direction `direction` from (s0, sd0); returns the
        list of solve_ivp pieces [(t_offset, sol)] and the end (t, s, sd, why)."""
        t_off, y = 0.0, np.array([s0, sd0], float)
        pieces = []
        side = side0
        for _ in range(8):
            piece = 0
            if self.tc is not None:
                ds = y[0] - self.tc
                motion = direction * (np.sign(y[1]) if y[1] != 0 else side)
                piece = int(np.sign(ds)) if abs(ds) > 1e-9 else int(motion)

            def rhs(t, yy, piece=piece, side=side):
                a = self.policy(pol, yy[0], yy[1], side, piece)
                return [direction * yy[1], direction * a]

            evs = []
            if self.tc is not None:
                # at a restart on theta_crit the event starts at zero: give it
                # the sign of the side the curve moves to instead
                e = lambda t, yy, ps=piece: (yy[0] - self.tc) if t > 0 else float(ps)
                e.terminal = True
                evs.append(("tc", e))
            if rest:
                e = lambda t, yy: yy[1] if t > 0 else float(side)
                e.terminal = True
                evs.append(("rest", e))
            if meet is not None:
                e = lambda t, yy: yy[1] - meet(yy[0])
                e.terminal = True
                e.direction = 1
                evs.append(("meet", e))
            if s_stop is not None:
                e = lambda t, yy: yy[0] - s_stop
                e.terminal = True
                evs.append(("stop", e))
            # an event at the start point itself does not count
            sol = solve_ivp(rhs, [0, t_end - t_off], y, events=[e for _, e in evs], **IVP)
            pieces.append((t_off, sol))
            hit = [
                (sol.t_events[i][-1], i)
                for i in range(len(evs))
                if len(sol.t_events[i]) and sol.t_events[i][-1] > 1e-12
            ]
            if not hit:
                if sol.status != 0:
                    raise RuntimeError(sol.message)
                return pieces, (t_off + sol.t[-1], sol.y[0, -1], sol.y[1, -1], "t_end")
            te, i = min(hit)
            ye = sol.sol(te)
            name = evs[i][0]
            if name == "tc":
                t_off += te
                y = np.array([self.tc, ye[1]])
                continue
            if name == "rest":
                ye[1] = 0.0
            return pieces, (t_off + te, ye[0], ye[1], name)
        raise RuntimeError("too many pieces")


def _at_s(pieces, s):
    """s_dot and time on a segment (s monotone) at s"""
    for t_off, sol in pieces:
        s_a, s_b = sol.y[0, 0], sol.y[0, -1]
        if min(s_a, s_b) <= s <= max(s_a, s_b):
            t = brentq(lambda t, sol=sol: sol.sol(t)[0] - s, sol.t[0], sol.t[-1], xtol=1e-15, rtol=1e-15)
            return sol.sol(t)[1], t_off + t
    return None


def _plan_reference(L, c, s0, s_goal, t_brake=None, s_low=None):
    """the plan's policy by solve_ivp.  Direct (t_brake None): forward with the
    greatest s'' from rest at s0 until it meets the goal curve (least s'',
    backward in time from the goal at rest).  With t_brake (the C's brake time,
    a grid choice of its retreat search): least s'' (moving backward) for
    t_brake, greatest s'' until rest, then the direct plan from there.
    Returns dict(T, t_rest, s_rest, t_sw, s_sw, sd_sw, nfev)."""
    R = _PolicyRef(L, c)
    out = {}
    t0 = 0.0
    if t_brake is not None:
        _, e1 = R.segment("min", 1, s0, 0.0, -1, t_end=t_brake)
        _, e2 = R.segment("max", 1, e1[1], e1[2], -1, rest=True)
        assert e2[3] == "rest", e2
        out.update(s_brake=e1[1], sd_brake=e1[2], t_rest=t_brake + e2[0], s_rest=e2[1])
        s0, t0 = e2[1], t_brake + e2[0]
    stop = (s_low if s_low is not None else s0) - 1e-3
    B, eB = R.segment("min", -1, s_goal, 0.0, 1, rest=False, s_stop=stop)
    meet = lambda s: (_at_s(B, s) or (-1.0,))[0] if s >= eB[1] else -1.0
    F, eF = R.segment("max", 1, s0, 0.0, 1, meet=meet, rest=True)
    if eF[3] != "meet":
        raise RuntimeError("forward curve ended (%s) at %r" % (eF[3], eF[:3]))
    _, tB = _at_s(B, eF[1])
    out.update(T=t0 + eF[0] + tB, t_sw=t0 + eF[0], s_sw=eF[1], sd_sw=eF[2], nfev=R.nfev)
    return out


def _fit_order(dts, errs):
    """least-squares slope of log|err| against log dt"""
    return float(np.polyfit(np.log(dts), np.log(np.abs(errs)), 1)[0])


def _ivp_compare(L, case, mode, dts):
    """the C plan at each dt against the solve_ivp reference of the same
    policy (the reference takes the C's retreat brake time, a grid choice of
    its search, and integrates everything else itself).  Returns the rows
    (dt, dT, ds_sw, dsd_sw, ds_rest) and the references."""
    rows, refs = [], []
    for dt in dts:
        c, st, arr, res, _ = _paper_plan(L, case, mode, dt=dt)
        assert st == 0
        sw = L.switches(res)
        if case == 0:
            r = _plan_reference(L, c, c["start"][0], c["goal"][0])
            ds_rest = 0.0
        else:
            r = _plan_reference(L, c, c["start"][0], c["goal"][0], t_brake=sw[0][1], s_low=sw[1][2])
            ds_rest = sw[1][2] - r["s_rest"]
        g = sw[-1]
        assert g[0] == SW_ACC_TO_DEC
        rows.append((dt, res.duration - r["T"], g[2] - r["s_sw"], g[3] - r["sd_sw"], ds_rest))
        refs.append(r)
    return np.array(rows), refs


@paper
@pytest.mark.parametrize("mode", MODE_IDS)
def test_fig3_converges_to_solve_ivp_reference(L, mode):
    """(a) fig3: the fixed-step plan against the same policy by solve_ivp
    (DOP853, rtol 1e-12, events at the switch).  The least admissible s''
    along the goal curve has kinks where the active constraint changes (e.g.
    at theta 1.2522 and 1.2828); the integrator cuts its steps there
    (CC_PHASE_KINKS, the default), so the errors are 40 times smaller than
    without (measured without: 1.2e-6 s at dt = 8 ms, 4.1e-8 s at 1 ms).
    They change sign with the kinks' places in their steps, so the order is a
    least-squares fit over five step sizes (2.2 measured: the kinks are cut
    at their located places, and what is left is no clean power of dt)."""
    dts = [8e-3, 4e-3, 2e-3, 1e-3, 5e-4]
    E, refs = _ivp_compare(L, 0, mode, dts)
    oT, os_, osd = (_fit_order(dts, E[:, k]) for k in (1, 2, 3))
    print(
        "fig3 %s: T_ref %.9f s; dT %s; fitted orders T %.2f, s_sw %.2f, sd_sw %.2f"
        % (mode, refs[0]["T"], E[:, 1], oT, os_, osd)
    )
    assert refs[0]["T"] == pytest.approx(1.5128419, abs=1e-6)
    assert min(oT, os_, osd) > 1.5, (oT, os_, osd)
    # measured: |dT| at most 3.2e-8 s (dt = 8 ms), 4.2e-11 s at 0.5 ms
    assert np.all(np.abs(E[:, 1]) < 1e-7) and abs(E[-1, 1]) < 1e-9, E[:, 1]
    assert np.all(np.abs(E[3:, 1]) < 5e-9), E[:, 1]
    assert abs(E[-1, 2]) < 1e-9 and abs(E[-1, 3]) < 1e-8, E[-1]


@paper
def test_fig4_paper_converges_to_solve_ivp_reference(L):
    """(a) fig4, paper mode, every segment by solve_ivp: backward with the
    least s'' until the C's brake time, braking to rest (event), forward with
    the greatest s'' (event at theta_crit, where the bound jumps from 20 to
    1.80, and the integration restarts there) until it meets the goal curve.
    The braking segments have constant bounds: the rest point agrees to
    1e-12.  The forward segment crosses the jump (located by the C to ~1e-12
    of a step, crossed with an Euler step of 1e-7 dt: error ~2e-9) and a kink
    of the greatest s'' at theta 1.0356, which the integrator cuts its step at
    (CC_PHASE_KINKS, the default).  The duration errors are then at the floor
    of the jump's crossing and the reference (~4e-11 s) from dt = 1 ms down,
    so they are asserted, not their slope (without the kink cuts: order about
    2, 1.6e-6 s at dt = 4 ms, 2.1e-8 s at 0.5 ms)."""
    dts = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4]
    E, refs = _ivp_compare(L, 1, "paper", dts)
    oT, os_, osd = (_fit_order(dts, E[:, k]) for k in (1, 2, 3))
    print(
        "fig4 paper: T_ref %s; dT %s; fitted orders T %.2f, s_sw %.2f, sd_sw %.2f"
        % ([r["T"] for r in refs], E[:, 1], oT, os_, osd)
    )
    assert np.all(np.abs(E[:, 4]) < 1e-12), E[:, 4]
    # measured: |dT| 6.1e-10, 5.5e-9, 1.6e-10, 6.2e-11, 4.3e-11 s (dt = 4 .. 0.25 ms);
    # the switch 7.9e-8 in s and 7.3e-7 in s_dot at 2 ms, below 5e-10 / 5e-9 from 1 ms
    assert np.all(np.abs(E[:, 1]) < 2e-8) and np.all(np.abs(E[2:, 1]) < 5e-10), E[:, 1]
    assert np.all(np.abs(E[:, 2]) < 3e-7) and np.all(np.abs(E[2:, 2]) < 2e-9), E[:, 2]
    assert np.all(np.abs(E[:, 3]) < 3e-6) and np.all(np.abs(E[2:, 3]) < 2e-8), E[:, 3]


@paper
def test_fig4_consistent_close_to_solve_ivp_reference(L):
    """(a) fig4, consistent mode (its retreat search costs O(1/dt^2): dt >= 1
    ms here).  The braking segment's bounds are smooth: the rest point
    converges at order about 4.  The forward segment has the jump and kinks
    (cut at, CC_PHASE_KINKS): its duration error is bounded (measured 9.6e-7,
    4.4e-7, 3.9e-9 s at dt = 4, 2, 1 ms; without the cuts 1.8e-7, 6.1e-7,
    2.3e-7 s, which fails the bound at 1 ms)."""
    dts = [4e-3, 2e-3, 1e-3]
    E, refs = _ivp_compare(L, 1, "consistent", dts)
    print("fig4 consistent: dT %s, ds_rest %s" % (E[:, 1], E[:, 4]))
    assert _fit_order(dts, E[:, 4]) > 3.5, E[:, 4]
    assert np.all(np.abs(E[:, 1]) < 3e-6) and abs(E[-1, 1]) < 3e-8, E[:, 1]


@paper
@pytest.mark.parametrize("mode", MODE_IDS)
def test_fig4_brake_time_is_the_solve_ivp_optimum(L, mode):
    """The retreat's brake time is the minimiser of the plan's duration
    T(t_brake) (golden-section search in the C): the same minimum is found by
    scipy's bounded minimiser over the solve_ivp reference of the whole plan
    (least s'' for t_brake, greatest s'' to rest, the direct plan from
    there).  T is flat at its minimum, so the brake times agree less closely
    than the durations (measured at 1 ms: 1.6e-7 s / 2.3e-7 s in T, 1.3e-5 s
    / 3e-6 s in t_brake, paper / consistent mode)."""
    from scipy.optimize import minimize_scalar

    c = L.paper_case(1, MODES[mode])
    _, st, arr, res, _ = _paper_plan(L, 1, mode, dt=1e-3)
    assert st == 0 and res.sw[0].kind == SW_RETREAT_BRAKE
    tb = res.sw[0].t

    def T(x):
        try:
            return _plan_reference(L, c, c["start"][0], c["goal"][0], t_brake=x, s_low=0.7)["T"]
        except (RuntimeError, FloatingPointError, AssertionError):
            return 10.0

    o = minimize_scalar(T, bounds=(tb - 0.004, tb + 0.004), method="bounded", options=dict(xatol=1e-7))
    print(
        "fig4 %s: C t_brake %.7f T %.9f; solve_ivp optimum t_brake %.7f T %.9f" % (mode, tb, res.duration, o.x, o.fun)
    )
    assert tb - 0.004 + 1e-4 < o.x < tb + 0.004 - 1e-4  # an interior minimum
    assert abs(res.duration - o.fun) < 1e-6, (res.duration, o.fun)
    assert abs(tb - o.x) < 1e-4, (tb, o.x)
    # the search's own bracket and the bound it states
    assert res.retreat_t_lo <= tb <= res.retreat_t_hi and res.retreat_t_hi - res.retreat_t_lo <= 2e-6
    assert 0 <= res.opt_gap < 1e-8


# ---------------------------------------------------------- fig 4 and theta_crit
@paper
@pytest.mark.parametrize("mode", MODE_IDS)
def test_fig4_start_admits_only_backward(L, mode):
    """Fig 4 (h = l, at rest at pi/3): no forward start is admissible.  Paper
    mode: the set is [-20, -10.83] (the paper's numbers); consistent mode:
    moving forward (s_dot -> 0+) needs s'' < 0, and the set at rest holds only
    s'' <= 0 (the block can stay or move back)."""
    c = L.paper_case(1, MODES[mode])
    s0 = c["start"][0]
    st, iv = L.paper_bounds(c, s0, 0.0)
    assert st == 0 and iv[-1][1] <= 0.0, iv
    assert _upper_at_rest(L, c, s0) < 0.0
    if mode == "paper":
        assert iv == [pytest.approx((-20.0, -10.83), abs=5e-3)]


@paper
@pytest.mark.parametrize("mode", MODE_IDS)
def test_fig4_backward_stop_forward(L, mode):
    """Fig 4: the plan moves backward first, brakes to rest, then pushes
    forward and reaches pi/2 at rest; the switch points are reported."""
    c, st, arr, res, traj = _paper_plan(L, 1, mode)
    assert st == 0, (L.ffi.string(L.lib.cc_status_str(st)), res.phase, res.fail_s, res.fail_sd)
    assert res.direct_status != 0  # not directly
    kinds = [x[0] for x in L.switches(res)]
    assert kinds[:2] == [SW_RETREAT_BRAKE, SW_REST] and kinds[-1] == SW_ACC_TO_DEC, kinds
    sw = L.switches(res)
    i_rest = int(np.argmax((arr[:, 2] == 0) & (arr[:, 0] > 0)))
    assert arr[1:i_rest, 2].max() < 0  # backward until the rest point
    assert arr[i_rest, 1] == pytest.approx(sw[1][2], abs=1e-12) and sw[1][2] < c["start"][0]
    assert np.all(arr[i_rest:, 2] >= 0)  # then forward only
    assert arr[-1, 1] == c["goal"][0] and arr[-1, 2] == 0.0
    # the forward start at the rest point is admissible (s_dot -> 0+)
    assert _upper_at_rest(L, c, sw[1][2]) > 0
    # every knot's s'' is admissible at that knot (knots at rest: on the side
    # the curve moves)
    out = L.ffi.new("cc_knot *")
    for i, (t_, s, sd, sdd) in enumerate(arr):
        if i + 1 < len(arr) and arr[i + 1, 0] == t_ and sd != 0:
            # the left limit at a switch or a jump of the bounds: the set just before
            assert L.lib.cc_eval(traj, res.n_knots, t_ - 1e-9, out) == 0
            s, sd = out.s, out.sd
        side = sd if sd != 0 else (1e-12 if t_ >= sw[1][1] else -1e-12)
        bst, iv = L.paper_bounds(c, s, side)
        assert bst == 0 and any(lo - 1e-6 <= sdd <= hi + 1e-6 for lo, hi in iv), (t_, s, sd, sdd, iv)


@paper
@pytest.mark.slow
@pytest.mark.parametrize("mode", MODE_IDS)
def test_fig4_retreat_probes_find_the_full_scans_optimum(L, mode):
    """The retreat search probes at most 64 braking states of the backward
    curve (every 16th or more) and refines the best by golden-section search:
    on fig4 it finds the optimum of the full scan (every braking state probed,
    retreat_stride = 1, no probe limit), to well below the search's tolerance
    in duration, with far fewer plans tried.  Bad settings are refused."""
    for dt in (1e-3, 2e-3) if mode == "paper" else (2e-3, 4e-3):
        _, st1, arr1, res1, _ = _paper_plan(L, 1, mode, dt=dt, retreat_stride=1, retreat_probes=0)
        _, st16, arr16, res16, _ = _paper_plan(L, 1, mode, dt=dt)
        assert st1 == 0 and st16 == 0, (dt, st1, st16)
        assert [x[0] for x in L.switches(res1)] == [x[0] for x in L.switches(res16)], dt
        assert res16.duration == pytest.approx(res1.duration, abs=1e-9), (dt, res16.duration, res1.duration)
        assert res16.sw[0].t == pytest.approx(res1.sw[0].t, abs=1e-4), dt
        assert res16.retreat_candidates < res1.retreat_candidates / 2, (
            dt,
            res16.retreat_candidates,
            res1.retreat_candidates,
        )
    c = L.paper_case(1, MODES[mode])
    for bad in (dict(retreat_stride=0), dict(retreat_probes=-1), dict(retreat_tol=0.0), dict(allow_retreat=3)):
        cfg = L.config(0.0, 1.0, 1e-3, **bad)
        st, _, _, _ = L.plan(cfg, L.lib.pp_bounds, c["ctx"], c["start"][0], 0.0, c["goal"][0], 0.0)
        assert st == 6, bad  # CC_BAD_ARG


@paper
@pytest.mark.parametrize(
    "h,expected,direct_edge", [(0.9, 1.070541, 0.912308), (1.0, 0.918721, 0.750131)], ids=["h=0.9l", "h=l"]
)
def test_theta_crit_first_motion(L, h, expected, direct_edge):
    """(d) theta_crit = asin(d / (h + 2 w tan alpha)) (Sec. VI-C) is where the
    greatest admissible s'' at rest (paper mode) changes sign (bisection on
    the C bounds).  Just above it (+1e-3) no forward start exists: the direct
    attempt is stuck at the start and the plan's first motion is backward.
    Just below it (-1e-3) the first motion of the direct attempt is forward,
    but that attempt stalls just past theta_crit (it arrives there slowly and
    beyond it the greatest s'' near rest is negative), so the plan retreats
    there too: the strategy does not switch at theta_crit.  Where the direct forward plan stops working is
    checked with the solve_ivp reference of the same policy (direct_edge: the
    C's value at dt = 1 ms, +/- 0.01).  Paper mode, dt = 2 ms (fast)."""
    mode, dt = "paper", 2e-3
    c = L.paper_case(1, MODES[mode])
    c["p"].h = h * c["p"].l
    tc = _theta_crit(c["p"])
    assert tc == pytest.approx(expected, abs=1e-6)
    a, b = tc - 0.05, tc + 0.05
    assert _upper_at_rest(L, c, a) > 0 > _upper_at_rest(L, c, b)
    for _ in range(50):
        m = 0.5 * (a + b)
        if _upper_at_rest(L, c, m) > 0:
            a = m
        else:
            b = m
    assert 0.5 * (a + b) == pytest.approx(tc, abs=1e-7)
    # just above: stuck at the start, the plan moves backward first
    _, st, arr, res, _ = _paper_plan(L, 1, mode, dt=dt, h=h, s_start=tc + 1e-3)
    assert st == 0
    assert res.direct_status == CC_STATUS["STUCK"]
    assert arr[1, 2] < 0 and arr[1, 1] < tc + 1e-3
    assert [x[0] for x in L.switches(res)][:2] == [SW_RETREAT_BRAKE, SW_REST]
    # just below: the direct attempt's first motion is forward ...
    cfg = L.config(c["s_min"], c["s_max"], dt)
    st, kn, _ = L.integrate(cfg, L.lib.pp_bounds, c["ctx"], 1, POLICY_MAX, tc - 1e-3, 0.0, 10 * dt)
    assert st == 0 and np.all(kn[1:, 2] > 0) and kn[-1, 1] > tc - 1e-3
    # ... but it stalls later, so the plan's first motion is backward too
    _, st, _, res, _ = _paper_plan(L, 1, mode, dt=dt, h=h, s_start=tc - 1e-3, allow_retreat=0)
    # (it crosses theta_crit slowly, and beyond it the greatest s'' at low
    # speed is negative: it comes to rest within a few mrad past theta_crit)
    assert st == CC_STATUS["STUCK"] and tc < res.fail_s < tc + 0.01 and res.fail_sd == 0.0
    _, st, arr, res, _ = _paper_plan(L, 1, mode, dt=dt, h=h, s_start=tc - 1e-3)
    assert st == 0 and arr[1, 2] < 0
    # where the direct forward plan stops working, by the solve_ivp reference
    for s0, expect in ((direct_edge - 0.01, True), (direct_edge + 0.01, False)):
        try:
            _plan_reference(L, c, s0, c["goal"][0])
            works = True
        except (RuntimeError, FloatingPointError):
            works = False
        assert works == expect, (s0, works)
        _, st, _, _, _ = _paper_plan(L, 1, mode, dt=dt, h=h, s_start=s0, allow_retreat=0)
        assert (st == 0) == expect, (s0, st)


@paper
@pytest.mark.parametrize("mode", MODE_IDS)
def test_far_below_theta_crit_goes_forward_directly(L, mode):
    """Fig 3's strategy with Fig 4's h: from a start well below theta_crit."""
    c = L.paper_case(1, MODES[mode])
    s0 = _theta_crit(c["p"]) - 0.25
    _, st, arr, res, _ = _paper_plan(L, 1, mode, s_start=s0)
    assert st == 0 and res.direct_status == 0
    assert np.all(arr[:, 2] >= 0) and arr[-1, 1] == c["goal"][0]


# ---------------------------------------------------------- controls
@paper
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", MODE_IDS)
def test_controls_resampled(L, case, mode):
    c, st, arr, res, traj = _paper_plan(L, case, mode)
    assert st == 0
    nqr = L.sizes["NQ_R"]
    period = 1e-3
    st, S, Q = L.resample(traj, res.n_knots, period, L.lib.pp_controls, c["ctx"], nqr)
    assert st == 0 and np.all(np.isfinite(Q))
    assert np.allclose(np.diff(S[:-1, 0]), period) and S[-1, 0] == res.duration
    # q_r integrates q_r_dot, and q_r_dot integrates q_r_ddot (trapezoid)
    for k in (0, 1):
        num = np.diff(Q[:, :, k], axis=0) / np.diff(S[:, 0])[:, None]
        mid = 0.5 * (Q[1:, :, k + 1] + Q[:-1, :, k + 1])
        scale = 1 + np.max(np.abs(Q[:, :, k + 1]))
        # s'' jumps at switches: allow those intervals
        bad = np.abs(num - mid) > 2e-3 * scale
        assert np.sum(np.any(bad, axis=1)) <= 2 * res.n_switch, (k, np.where(bad)[0][:10])


# ------------------------------------------------ LP recheck (independent)
def _lp_context(mode, case):
    import cload
    import reference as R

    lib = cload.require("paper_pr")
    data = cload.scene_data("paper_pr")
    values = dict(R.parameter_sets(data))["case " + data["case"][case]["name"]]
    p = lib.params_from(values)
    st, a, b = lib.range(p)
    assert st == lib.OK
    return R, R.Model(data, values), lib.qfun(p), a, b


def _blocking_contacts(R, pp, sd, motion, sdd, tol):
    """contacts whose one-edge (sliding) force direction makes the LP infeasible:
    giving that contact its full cone restores feasibility"""
    from scipy.optimize import linprog

    names = []
    for i, stc in enumerate(pp.contacts):
        gens = R.generators(pp, motion)
        gens = [g for g in gens if g[0].name != stc.name] + [(stc, stc.e_plus), (stc, stc.e_minus)]
        W = np.array([s_.wrench(f) for s_, f in gens]).T
        A_eq, b_eq = R._system(pp, sd, motion)[:2]
        A = np.hstack([A_eq[:, :1], -W])
        r = linprog(
            np.zeros(A.shape[1]),
            A_eq=A,
            b_eq=b_eq,
            bounds=[(sdd - tol, sdd + tol)] + [(0, None)] * W.shape[1],
            method="highs",
        )
        if r.status == 0:
            names.append(stc.name)
    return names or ["(several)"]


def _lp_recheck(L, case, mode, period):
    """(b) every resampled point and the midpoint between consecutive points:
    the LP reference (tests/reference.py, own geometry and Newton-Euler) finds
    contact forces in their cones for the trajectory's s''.  Returns the
    failures as strings naming time and contact."""
    c, st, arr, res, traj = _paper_plan(L, case, mode)
    assert st == 0
    R, model, qf, a, b = _lp_context(mode, case)
    st, S, _ = L.resample(traj, res.n_knots, period)
    assert st == 0
    out = L.ffi.new("cc_knot *")
    pts = [tuple(x) for x in S]
    for t0, t1 in zip(S[:-1, 0], S[1:, 0]):
        assert L.lib.cc_eval(traj, res.n_knots, 0.5 * (t0 + t1), out) == 0
        pts.append((out.t, out.s, out.sd, out.sdd))
    tol = 2e-3  # s'' (rad/s^2); Theta = 20: the resampled s'' is linear between knots
    fails = []
    T = res.duration
    for t_, s, sd, sdd in pts:
        if sd == 0.0:  # at rest: the side the trajectory arrives from / leaves to
            tn = t_ + 1e-6 if t_ + 1e-6 <= T else t_ - 1e-6
            assert L.lib.cc_eval(traj, res.n_knots, tn, out) == 0
            sd = math.copysign(1e-12, out.sd)
        pp = R.path_point(model, qf, min(max(s, a), b), a, b)
        ref = R.bounds(pp, sd, mode)
        if any(lo - tol <= sdd <= hi + tol for lo, hi in ref.intervals):
            continue
        if mode == "paper":
            motion = 1
        else:
            motion = int(np.sign(sd)) if sd != 0 else int(np.sign(sdd))
        who = _blocking_contacts(R, pp, sd, motion, sdd, tol)
        fails.append(
            "t=%.6f s=%.6f s_dot=%.6f s''=%.4f: LP set %s; blocked at contact %s"
            % (t_, s, sd, sdd, ref.intervals, ", ".join(who))
        )
    return fails, len(pts)


@paper
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", MODE_IDS)
def test_trajectory_rechecked_with_lp_reference_coarse(L, case, mode):
    fails, n = _lp_recheck(L, case, mode, period=0.02)
    assert not fails, "%d of %d points infeasible:\n" % (len(fails), n) + "\n".join(fails[:10])


@paper
@pytest.mark.slow
@pytest.mark.parametrize("case", [0, 1], ids=["fig3", "fig4"])
@pytest.mark.parametrize("mode", MODE_IDS)
def test_trajectory_rechecked_with_lp_reference_every_sample(L, case, mode):
    fails, n = _lp_recheck(L, case, mode, period=1e-3)
    assert not fails, "%d of %d points infeasible:\n" % (len(fails), n) + "\n".join(fails[:10])


# ------------------------------------------------------ toppra comparison
@paper
@pytest.mark.parametrize(
    "case,mode",
    [(0, "paper"), (0, "consistent"), (1, "paper"), (1, "consistent")],
    ids=["fig3-paper", "fig3-consistent", "fig4-paper", "fig4-consistent"],
)
def test_duration_matches_toppra(L, case, mode):
    """(c) on the segment with s_dot >= 0 (fig3: all of it; fig4: from the
    rest point after the backward motion to the goal) toppra, fed the same
    u1, u2, u3 and F_A(direction +1) as a linear constraint, gives the same
    duration within 1%.  toppra's collocation error is O(1/N) here (the
    braking bound at the goal is only -0.05): 12,801 grid points."""
    pytest.importorskip("toppra")
    c, st, arr, res, traj = _paper_plan(L, case, mode)
    assert st == 0
    if case == 0:
        s0, t0 = c["start"][0], 0.0
    else:
        sw = L.switches(res)
        assert sw[1][0] == SW_REST
        s0, t0 = sw[1][2], sw[1][1]
    T_cc = res.duration - t0
    T_tp, _ = toppra_duration(L, c, s0, c["goal"][0], n_grid=12801)
    print("case %d %s: cc_phase %.6f s, toppra %.6f s" % (case, mode, T_cc, T_tp))
    assert T_tp is not None
    assert T_cc == pytest.approx(T_tp, rel=1e-2)


# ------------------------------------------------------------- figures
@paper
def test_figures_script_writes_pngs(tmp_path):
    """examples/figures.py (matplotlib, Agg) runs and writes non-empty PNGs."""
    pytest.importorskip("matplotlib")
    out = subprocess.run(
        [os.path.join(ROOT, ".venv", "bin", "python"), os.path.join(ROOT, "examples", "figures.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    names = sorted(os.listdir(tmp_path))
    assert names == ["fig3_phase.png", "fig4_phase.png", "fig4_strip.png"], names
    for n in names:
        data = open(tmp_path / n, "rb").read()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20000, (n, len(data))


# ------------------------------------------- jumps of the bounds (toy)
def test_jump_is_a_knot_pair_and_never_interpolated(L):
    """Greatest s'' = 3 for s < 0.4, 1 beyond (kind 3): the exact motion from
    rest is piecewise parabolic.  The step that holds the jump is cut there;
    its end is stored twice (left limit 3, then 1), the state after the jump
    is exact to ~1e-7 dt * jump, and neither cc_eval nor cc_resample gives an
    s'' between 1 and 3 (no interpolation across the jump)."""
    p = L.toy(3, a0=3.0, a1=1.0, s1=0.4, A=10.0)
    dt = 0.01
    cfg = L.config(-2, 3, dt)
    st, arr, _ = L.integrate(cfg, L.lib.toy_bounds, p, 1, POLICY_MAX, 0.0, 0.0, 1.0)
    assert st == 0
    tj = math.sqrt(2 * 0.4 / 3.0)  # time of the jump
    i = np.where(np.diff(arr[:, 0]) == 0)[0]
    assert len(i) == 1, i
    i = i[0]
    assert arr[i, 3] == 3.0 and arr[i + 1, 3] == 1.0
    assert arr[i, 0] == pytest.approx(tj, abs=1e-7 * dt * 2 + 1e-12)
    # exact state at the end: sd = 3 tj + (t - tj), s = 0.4 + 3 tj (t - tj) + (t - tj)^2 / 2
    T = arr[-1, 0]
    assert arr[-1, 2] == pytest.approx(3 * tj + (T - tj), abs=1e-8)
    assert arr[-1, 1] == pytest.approx(0.4 + 3 * tj * (T - tj) + 0.5 * (T - tj) ** 2, abs=1e-8)
    kn = L.ffi.new("cc_knot[]", len(arr))
    for k, row in enumerate(arr):
        kn[k].t, kn[k].s, kn[k].sd, kn[k].sdd = row
    st, S, _ = L.resample(kn, len(arr), 1e-4)
    assert st == 0
    assert np.all((np.abs(S[:, 3] - 3.0) < 1e-12) | (np.abs(S[:, 3] - 1.0) < 1e-12)), S[
        (np.abs(S[:, 3] - 3.0) > 1e-12) & (np.abs(S[:, 3] - 1.0) > 1e-12)
    ][:5]
    assert np.all(S[S[:, 0] < tj - 1e-9, 3] == 3.0) and np.all(S[S[:, 0] >= arr[i, 0], 3] == 1.0)


def _build_driver(source, name, precision, tmp_path):
    """A C driver of the runtime, built with the strict flags in double or
    in float (-DCC_SINGLE); returns the executable's path."""
    src = tmp_path / (name + ".c")
    src.write_text(source)
    exe = str(tmp_path / name)
    flags = ["-DCC_SINGLE"] if precision == "float" else []
    r = subprocess.run(
        ["gcc"] + STRICT + flags + ["-I", RUNTIME, str(src)] + RUNTIME_SRCS + ["-o", exe, "-lm"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return exe


JUMP_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "cc_phase.h"
/* greatest s'' = A_LO for s < S_JUMP, A_HI beyond; counts the calls.
 * argv: s_jump a_lo a_hi s0 sd0 t_end [width value status]: optionally a
 * thin zone [s_jump, s_jump + width) just past the jump where the greatest
 * s'' is `value` (a numerical layer), or where the callback returns
 * `status` if that is not 0 */
typedef struct { long *calls; cc_real s_jump, a_lo, a_hi, width, value; int status; } toy_ctx;
static int cb(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const toy_ctx *c = (const toy_ctx *)ctx;
    (void)sd;
    ++*c->calls;
    lohi[0][0] = CC_R(-30.0);
    lohi[0][1] = s < c->s_jump ? c->a_lo : c->a_hi;
    *n = 1;
    if (s >= c->s_jump && s < c->s_jump + c->width) {
        if (c->status != 0) { *n = 0; return c->status; }
        lohi[0][1] = c->value;
    }
    return 0;
}
static cc_knot kn[8000];
int main(int argc, char **argv)
{
    cc_config cfg; cc_result res; int n = 0, st, i, pairs = 0, below = 0, decr = 0; long calls = 0;
    toy_ctx c;
    if (argc != 7 && argc != 10) return 2;
    c.calls = &calls; c.s_jump = (cc_real)atof(argv[1]);
    c.a_lo = (cc_real)atof(argv[2]); c.a_hi = (cc_real)atof(argv[3]);
    c.width = argc == 10 ? (cc_real)atof(argv[7]) : CC_R(0.0);
    c.value = argc == 10 ? (cc_real)atof(argv[8]) : CC_R(0.0);
    c.status = argc == 10 ? atoi(argv[9]) : 0;
    st = cc_config_default(&cfg, CC_R(-2.0), CC_R(3.0), CC_R(1e-3));
    if (st == 0)
        st = cc_integrate(&cfg, cb, &c, 1, CC_POLICY_MAX, CC_R(0.0), (cc_real)atof(argv[4]),
                          (cc_real)atof(argv[5]), (cc_real)atof(argv[6]), 1, kn, 8000, &n, &res);
    for (i = 1; i < n; ++i) {
        decr += kn[i].t < kn[i - 1].t;
        if (!(kn[i].t > kn[i - 1].t)) { ++pairs; below += kn[i].s < c.s_jump; }
        if (c.width > CC_R(0.0) && c.status == 0 && kn[i].sdd == c.value) ++below;   /* a knot in the layer */
    }
    if (n < 1) return 1;
    printf("%d %d %ld %d %d %d %.17g %.17g %.17g\n", st, n, calls, pairs, below, decr,
           (double)kn[n - 1].t, (double)kn[n - 1].s, (double)kn[n - 1].sd);
    return 0;
}
"""


def _exact_jump(sj, alo, ahi, s0, sd0, T):
    """s'' = alo until s = sj, then ahi: the state at time T"""
    if alo == 0:
        tj = (sj - s0) / sd0
    else:
        tj = (-sd0 + math.sqrt(sd0**2 + 2 * alo * (sj - s0))) / alo
    v = sd0 + alo * tj
    return sj + v * (T - tj) + 0.5 * ahi * (T - tj) ** 2, v + ahi * (T - tj)


# (a layer 1e-10 wide in s is below float resolution: thin_layer in double only)
@pytest.mark.parametrize(
    "case,precision",
    [
        (c, p)
        for c in ("from_rest", "slow_near_jump", "thin_layer", "failing_sliver")
        for p in ("double", "float")
        if (c, p) != ("thin_layer", "float")
    ],
)
def test_jump_is_crossed_in_float_as_in_double(precision, case, tmp_path):
    """The runtime in float (-DCC_SINGLE) crosses a jump of the bounds like the
    double one, against the exact piecewise-parabolic motion, dt = 1 ms.
    from_rest: s'' = 3 up to s = 0.4, then 1, from rest, for 1 s.  (The Euler
    crossing used to be 1e-7 dt wide; in float that moves neither s nor t, the
    curve stayed at the jump, and the buffer filled with jump pairs:
    CC_MAX_STEPS, 620,000 calls.)  slow_near_jump: s'' = 1, then 3 beyond
    s = 0.3, from just below it with s_dot = 1e-3, for 50 ms: there the
    crossing moves s_dot but not s, and the state after the jump must still
    be past it.  Checks: one jump, stored as one knot pair whose second knot
    is past the jump; times never decrease; the end exactly at t_end; the
    state within the integrator's rounding over N steps, 4 N u |value|, plus
    the crossing's width times the jump, plus, where the crossing cannot move
    s (slow_near_jump), the error of the RK4 step over the bracket that the
    runtime takes instead: at most |jump| / 3 times the jump's time in its
    step (only the last RK4 stage sees the value after the jump).
    thin_layer: s'' = 20, then 1.8 beyond s = 0.5, with a layer of -20 just
    past the jump, 1e-10 wide in s (the generated bounds have such layers
    where a ratio's denominator changes sign): no knot may carry the layer's
    value (double only: float cannot resolve it).  failing_sliver: the
    callback fails (SINGULAR) on [0.3, 0.3 + 1e-7) just past the jump, as in
    slow_near_jump: the step must still get past it.  Both were found by a
    review: the check after the crossing used to take the layer for the far
    side, and to be skipped when the bracket's far end had failed."""
    exe = _build_driver(JUMP_DRIVER, "jump", precision, tmp_path)
    zone = []
    if case == "from_rest":
        sj, alo, ahi, s0, sd0, t_end = 0.4, 3.0, 1.0, 0.0, 0.0, 1.0
    elif case == "thin_layer":
        sj, alo, ahi, s0, sd0, t_end = 0.5, 20.0, 1.8, 0.0, 1.0, 0.5
        zone = [1e-10, -20.0, 0]
    else:
        sj, alo, ahi, t_end = 0.3, 1.0, 3.0, 0.05
        s0, sd0 = (0.3 - 1e-7, 1e-3) if precision == "float" else (0.3 - 1e-15, 1e-9)
        if case == "failing_sliver":
            zone = [1e-7 if precision == "float" else 1e-14, 0.0, 4]
    # the thin layer at 20 places of the jump within a step
    for sj_k in [sj + 1e-4 * k / 20 for k in range(20)] if case == "thin_layer" else [sj]:
        _check_jump_run(exe, case, precision, sj_k, alo, ahi, s0, sd0, t_end, zone)


def _check_jump_run(exe, case, precision, sj, alo, ahi, s0, sd0, t_end, zone):
    u = 2.0**-24 if precision == "float" else 2.0**-53
    out = subprocess.run(
        [exe] + [repr(x) for x in (sj, alo, ahi, s0, sd0, t_end)] + [str(z) for z in zone],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    f = out.stdout.split()
    st, n, calls, pairs, below, decr = map(int, f[:6])
    T, s, sd = map(float, f[6:])
    assert st == 0, CC_STATUS.get(st, st)
    assert pairs == 1 and below == 0, (sj, pairs, below)  # one jump, crossed
    assert decr == 0
    steps = t_end / 1e-3
    assert n <= steps + 3 and calls <= 7 * steps + 300, (n, calls)
    assert T == pytest.approx(t_end, rel=2 * u, abs=0) and T == float(
        np.float32(t_end) if precision == "float" else t_end
    )
    s_x, sd_x = _exact_jump(sj, alo, ahi, s0, sd0, T)
    jump = abs(ahi - alo)
    wcross = 16 * u * 16 + 2e-10 * jump  # crossing width (jump_wmin, bracket) times the jump
    tj = (-sd0 + math.sqrt(sd0**2 + 2 * alo * (sj - s0))) / alo
    if case == "slow_near_jump":
        assert tj < 1e-3  # the jump is in the first step
        wcross += jump / 3 * tj  # RK4 over the bracket, which starts at the step's start
    if case == "failing_sliver":
        wcross += jump / 3 * 1e-3  # the far end that evaluated: at most the whole step
    tol = 4 * steps * u * 2.1 + wcross
    assert sd == pytest.approx(sd_x, abs=tol)
    assert s == pytest.approx(s_x, abs=tol)


JUNK_DRIVER = r"""
#include <stdio.h>
#include <math.h>
#include "cc_phase.h"
/* s'' in [-10, 3] for s < 0.4, [-10, 1] beyond (a jump: cut, bisected,
 * checked); on call number `bad` (if >= 0) the callback returns malformed
 * data of kind `kind` instead */
typedef struct { long *calls; long bad; int kind; } junk_ctx;
static int cb(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const junk_ctx *c = (const junk_ctx *)ctx;
    long k = (*c->calls)++;
    (void)sd;
    lohi[0][0] = CC_R(-10.0);
    lohi[0][1] = s < CC_R(0.4) ? CC_R(3.0) : CC_R(1.0);
    *n = 1;
    if (k != c->bad) return 0;
    switch (c->kind) {
    case 0: *n = 7; return 0;             /* too many intervals */
    case 1: lohi[0][0] = lohi[0][1] + CC_R(1.0); return 0;   /* lo > hi */
    case 2: lohi[0][1] = (cc_real)NAN; return 0;
    default: return 42;                   /* unknown status */
    }
}
static cc_knot kn[20000], work[40000], smp[2000];
static cc_real q[2000], dq[2000], ddq[2000];
/* a controls callback that returns OK with a non-finite command */
static int bad_controls(const void *ctx, cc_real s, cc_real sd, cc_real sdd, int nq_r, cc_real *qr, cc_real *dqr, cc_real *ddqr)
{
    (void)ctx; (void)sd; (void)sdd;
    if (nq_r != 1) return 6;
    qr[0] = s; dqr[0] = s > CC_R(0.5) ? (cc_real)NAN : CC_R(0.0); ddqr[0] = CC_R(0.0);
    return 0;
}
static int run(int which, const cc_config *cfg, junk_ctx *c, cc_result *res)
{
    int n = 0;
    if (which == 0)
        return cc_integrate(cfg, cb, c, 1, CC_POLICY_MAX, CC_R(0.0), CC_R(0.0), CC_R(0.0), CC_R(0.8), 1, kn, 20000, &n, res);
    /* which 2: a plan that fails (its trajectory buffer is too short) */
    return cc_plan(cfg, cb, c, CC_R(0.0), CC_R(0.0), CC_R(1.0), CC_R(0.0), kn, which == 1 ? 20000 : 300,
                   work, 40000, res);
}
int main(void)
{
    static const char *name[3] = {"integrate", "plan", "failing_plan"};
    cc_config cfg; cc_result res; int st, clean, kind, which, ns = 0; long calls, total, k, wrong, tried;
    junk_ctx c;
    if (cc_config_default(&cfg, CC_R(-1.0), CC_R(2.0), CC_R(1e-3)) != CC_OK) return 1;
    /* the direct plan only: the retreat search (CC_RETREAT_ALWAYS) would
     * multiply the calls, and this driver re-runs the plan once per call */
    cfg.allow_retreat = CC_RETREAT_IF_STUCK;
    for (which = 0; which < 3; ++which) {
        c.calls = &calls; c.bad = -1; c.kind = 0; calls = 0; tried = 0; wrong = 0;
        clean = run(which, &cfg, &c, &res);
        if ((clean == CC_OK) != (which < 2)) return 2;
        total = calls;
        for (k = 0; k < total; ++k) {
            kind = (int)(k % 4);      /* each call index with one kind */
            c.bad = k; c.kind = kind; calls = 0;
            st = run(which, &cfg, &c, &res);
            ++tried;
            if (st != CC_CB_ERROR || res.status != CC_CB_ERROR || res.n_switch != 0) ++wrong;
        }
        printf("%s %d %ld %ld %ld\n", name[which], clean, total, tried, wrong);
    }
    c.bad = -1; calls = 0;
    st = run(1, &cfg, &c, &res);
    if (st == CC_OK)
        st = cc_resample(kn, res.n_knots, CC_R(1e-3), bad_controls, NULL, 1, smp, q, dq, ddq, 2000, &ns);
    printf("resample %d\n", st);
    return 0;
}
"""


@pytest.mark.parametrize("precision", ["double", "float"])
def test_malformed_callback_data_at_any_call_fails_the_result(precision, tmp_path):
    """Junk from the callback (too many intervals, lo > hi, NaN, an unknown
    status) at any single call of a curve or a plan that crosses a jump of the
    bounds gives CC_CB_ERROR, also where the call was only a probe (the jump's
    bisection, the check after the crossing).  Found by the runtime fuzzer:
    such probes used to swallow it and return OK.  Also when the plan fails
    anyway (its buffer too short): the status is CC_CB_ERROR, not the other
    failure.  And cc_resample refuses a controls callback that returns OK with
    a non-finite command (found by a review)."""
    exe = _build_driver(JUNK_DRIVER, "junk", precision, tmp_path)
    out = subprocess.run([exe], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, (out.returncode, out.stdout, out.stderr)
    rows = [l.split() for l in out.stdout.splitlines()]
    assert [r_[0] for r_ in rows] == ["integrate", "plan", "failing_plan", "resample"]
    for name, clean, total, tried, wrong in rows[:3]:
        assert int(total) > 1000 and int(tried) == int(total), (name, total, tried)
        assert int(wrong) == 0, (name, wrong, tried)  # CC_CB_ERROR, no switches
    assert int(rows[2][1]) == CC_STATUS["MAX_STEPS"]  # the failing plan, clean
    assert int(rows[3][1]) == CC_STATUS["CB_ERROR"]  # controls OK with a NaN command
