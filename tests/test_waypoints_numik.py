"""Waypoints with numeric inverse kinematics (issue 24 items 1, 2): scenes/block_waypoints.toml built
with `[path] ik = "numeric"` (the arm's joints solved at run time by runtime/cc_ik.c on the runtime
spline's pose), with a new set of waypoints set at run time as a firmware would. Checked against
things the numeric build does not share:

* the closed-form build (generated/block_waypoints, the law of cosines on the same spline): q, q',
  q'' and the s'' bounds to 1e-10;
* the fingertip at C along the new path, from the numeric q and the arm's geometry written here;
* the s'' bounds against the LP of tests/reference.py (forces and s'', with q', q'' by finite
  differences of the numeric q), at random phase points.
"""

import math
import re

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import cload
import reference as R
from contactgen.api import api

from test_waypoints import KNOTS, NAME, THETA, XS, new_params

NUM = f"{NAME}_num"
SLOW = pytest.mark.slow  # the fixture's build: a derivation and two compiles, ~20 s on a shared machine


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    """(numeric build, closed-form build) of block_waypoints."""
    closed = cload.require(NAME)
    tmp = tmp_path_factory.mktemp("wpnum")
    text = (cload.ROOT / "scenes" / f"{NAME}.toml").read_text()
    text = re.sub(r'^name = "[^"]*"', f'name = "{NUM}"', text, count=1, flags=re.M)
    text = re.sub(r"^\[path\]$", '[path]\nik = "numeric"', text, count=1, flags=re.M)
    (tmp / f"{NUM}.toml").write_text(text)
    api.generate(tmp / f"{NUM}.toml", tmp / "gen", budget=240)  # a shared machine: wall-clock budget
    saved, cload.GENERATED = cload.GENERATED, tmp / "gen"
    try:
        num = cload.CScene(NUM)
    finally:
        cload.GENERATED = saved
    assert "cc_ik_solve" in (tmp / "gen" / NUM / f"{NUM}.c").read_text()  # the runtime's solver, not a copy
    return num, closed


@SLOW
def test_numeric_joints_agree_with_closed_form_on_new_waypoints(libs):
    num, closed = libs
    pn, pc = new_params(num), new_params(closed)
    assert num.check_params(pn) == num.OK and num.range(pn) == (num.OK, KNOTS[0], KNOTS[-1])
    for s in np.r_[KNOTS, np.linspace(0, 1.6, 61)]:
        sa, qa, dqa, ddqa = num.path(pn, s)
        sb, qb, dqb, ddqb = closed.path(pc, s)
        assert sa == sb == num.OK, s
        assert np.max(np.abs(qa - qb)) < 1e-10 and np.max(np.abs(dqa - dqb)) < 1e-10, s
        assert np.max(np.abs(ddqa - ddqb)) < 1e-10 * (1 + np.max(np.abs(ddqb))), s
    for s, sd in ((0.1, 0.0), (0.7, 0.6), (1.35, -0.4), (1.55, 1.1)):
        (sa, ia), (sb, ib) = num.bounds(pn, "paper", s, sd), closed.bounds(pc, "paper", s, sd)
        assert sa == sb and len(ia) == len(ib), (s, sd)
        for (lo, hi), (rlo, rhi) in zip(ia, ib):
            assert abs(lo - rlo) <= 1e-10 * (1 + abs(rlo)) and abs(hi - rhi) <= 1e-10 * (1 + abs(rhi))


@SLOW
def test_fingertip_holds_c_along_the_new_path(libs):
    num, _ = libs
    p = new_params(num)
    h, L, W = (num.param_dict(p)[k] for k in ("h", "l", "w"))
    for s in np.linspace(0, 1.6, 33):
        st, q, _, _ = num.path(p, s)
        assert st == num.OK
        x, y, t, q1, q2 = q
        c_obj = np.array([x, y]) + R.rot(t) @ np.array([h - L, -W])
        tip = (
            np.array([1.3, -0.2])
            + 0.7 * np.array([math.cos(q1), math.sin(q1)])
            + 0.7 * np.array([math.cos(q1 + q2), math.sin(q1 + q2)])
        )
        assert tip == pytest.approx(c_obj, abs=1e-12)
        assert q2 > 0  # the file's branch (elbow down, q2 = 1.5 near the start)


@SLOW
def test_numeric_bounds_against_the_lp(libs):
    num, _ = libs
    p = new_params(num)
    model = R.Model(cload.scene_data(NAME), num.param_dict(p))
    qf = num.qfun(p)
    rng = np.random.default_rng(23)
    checked = 0
    for s, sd in zip(rng.uniform(0.01, 1.59, 40), rng.uniform(-1.2, 1.5, 40)):
        pp = R.path_point(model, qf, float(s), 0.0, 1.6)
        if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
            continue
        ref = R.bounds(pp, float(sd), "paper")
        st, ivs = num.bounds(p, "paper", s, sd)
        assert (st == num.OK) == ref.feasible, (s, sd)
        for (lo, hi), (rlo, rhi) in zip(ivs, ref.intervals if st == num.OK else []):
            assert lo == pytest.approx(rlo, rel=1e-6, abs=1e-6) and hi == pytest.approx(rhi, rel=1e-6, abs=1e-6)
        checked += 1
    assert checked >= 30


@SLOW
def test_plan_over_new_waypoints_matches_closed_form(libs):
    num, closed = libs
    a = num.api.plan(0.0, 1.6, dt=1e-3, params=new_params(num))
    b = closed.api.plan(0.0, 1.6, dt=1e-3, params=new_params(closed))
    assert a.ok and b.ok
    assert a.t[-1] == pytest.approx(b.t[-1], rel=1e-9)
    assert len(THETA) == len(XS) == len(KNOTS)


# scenes/block_3r_waypoints.toml: the 3R arm (no closed form) on the step, new waypoints at run time
STEP = "block_3r_waypoints"
STEP_KNOTS = [0.0, 0.2, 0.5, 0.8, 1.1, 1.3]
STEP_THETA = [0.75, 0.8, 1.0, 1.25, 1.45, 1.5]  # 6 of the 8 slots: a slower start, stopping short of upright


def test_block_3r_waypoints_keeps_its_contacts_on_new_waypoints():
    """From the C's q with new waypoints: B on the floor, the apex (0, d) on the lower face, the 3R
    fingertip (the arm's geometry written here) at C, the wrist the given -0.42 - 0.35 s."""
    lib = cload.require(STEP)
    fields = {f"wp_s_{i}": v for i, v in enumerate(STEP_KNOTS)}
    fields.update({f"wp_theta_{i}": v for i, v in enumerate(STEP_THETA)})
    p = lib.params(wp_n=len(STEP_KNOTS), **fields)
    assert lib.check_params(p) == lib.OK and lib.range(p) == (lib.OK, 0.0, 1.3)
    v = lib.param_dict(p)
    L, W, d, h = v["l"], v["w"], v["d"], v["h"]
    theta = CubicSpline(STEP_KNOTS, STEP_THETA, bc_type="natural")
    for s in np.linspace(0.0, 1.3, 27):
        st, q, _, _ = lib.path(p, s)
        assert st == lib.OK, s
        x, y, t, q1, q2, q3 = q
        assert t == pytest.approx(float(theta(s)), abs=1e-12)  # the spline's pose
        b = np.array([x, y]) + R.rot(t) @ np.array([-L, -W])
        assert b[1] == pytest.approx(0.0, abs=1e-12)
        apex_local = R.rot(t).T @ (np.array([0.0, d]) - np.array([x, y]))
        assert apex_local[1] == pytest.approx(-W, abs=1e-12) and -L < apex_local[0] < L
        c_obj = np.array([x, y]) + R.rot(t) @ np.array([h - L, W])
        a1, a2, a3 = q1, q1 + q2, q1 + q2 + q3
        tip = np.array([v["bx"], v["by"]]) + sum(
            ln * np.array([math.cos(a), math.sin(a)]) for ln, a in ((v["l1"], a1), (v["l2"], a2), (v["l3"], a3))
        )
        assert tip == pytest.approx(c_obj, abs=1e-12)
        assert q3 == pytest.approx(-0.42 - 0.35 * s, abs=1e-15)
    plan = lib.api.plan(0.0, 1.3, dt=1e-3, params=p)
    assert plan.ok and plan.s[-1] == pytest.approx(1.3)
