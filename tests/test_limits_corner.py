"""A plan through a corner of the acceleration limits' maximum-velocity curve (issue 24 item 3):
paper_pr with vmax 0.6 / 0.25 and amax 1 / 1 on its joints, the h = 0.5 l path from s = 0.8 to
pi/2 at rest. Where q2'(s) = 0 (s0 ~ 1.19029) q2's acceleration row bounds s_dot alone (s_dot <=
sqrt(amax_2 / |q2''|)), and the MVC has a V there; the set just below its corner is wide. The
time-optimal plan rides q1's velocity limit, brakes onto the corner and leaves it with the
greatest s''. cc_plan ended in COARSE_DT there (a backward curve's step of dt across the stiff
curve next to the corner); it now switches at the corner (runtime/cc_phase_plan_vlc.c,
ccp_mvc_vertex). Checked independently: the duration against the dynamic program of
tests/mintime_reference.py over the generated bounds and against toppra 0.6.10 (the test extras:
its own joint velocity and acceleration constraints, the cone as in tests/test_limits_toppra.py),
the corner's place and height from the generated path's q2', q2'' (scipy's brentq), and both
limits at every knot from the path's derivatives."""

import numpy as np
import pytest

import cload

pytestmark = pytest.mark.slow  # the scene's build (10 to 25 s) in the first test
ROOT = cload.ROOT
FREE = '  { name = "q1", type = "prismatic" },\n  { name = "q2", type = "revolute" },'
LIMITED = (
    '  { name = "q1", type = "prismatic", vmax = 0.6, amax = 1.0 },\n'
    '  { name = "q2", type = "revolute", vmax = 0.25, amax = 1.0 },'
)
VMAX, AMAX = np.array([0.6, 0.25]), np.array([1.0, 1.0])
START, GOAL = 0.8, float(np.pi / 2)


@pytest.fixture(scope="module")
def corner(tmp_path_factory):
    import contactgen

    text = (ROOT / "scenes" / "paper_pr.toml").read_text()
    assert FREE in text
    d = tmp_path_factory.mktemp("corner")
    f = d / "vacc_corner.toml"
    f.write_text(text.replace(FREE, LIMITED).replace('name = "paper_pr"', 'name = "vacc_corner"'))
    sc = contactgen.build(f, cache_dir=d / "cache")
    return sc, sc.params(h=0.5 * float(sc.params().l)), {}


def _plans(corner):
    """Both modes' plans (dt 1e-3), planned once; a failed plan raises StatusError (COARSE_DT before)."""
    sc, p, plans = corner
    for m in ("paper", "consistent"):
        if m not in plans:
            plans[m] = sc.plan((START, 0.0), (GOAL, 0.0), params=p, mode=m, dt=1e-3)
    return sc, p, plans


def _joints(sc, p, s):
    r = sc.path(np.atleast_1d(s), params=p)
    return np.asarray(r.dq, dtype=float)[:, 3:], np.asarray(r.ddq, dtype=float)[:, 3:]


def test_the_plan_through_the_corner_is_ok_and_the_dynamic_programs(corner):
    import mintime_reference as mr

    sc, p, plans = _plans(corner)
    plan = plans["paper"]
    assert abs(plans["consistent"].duration - plan.duration) <= 1e-9 * plan.duration
    ref, err, _ = mr.converged(mr.api_bounds(sc, p, "paper"), START, GOAL, float(sc.range(p)[0]) + 1e-6, retreat=False)
    assert err < 2e-3 * ref and abs(plan.duration - ref) <= 1e-3 * ref, (plan.duration, ref, err)
    # the limits hold at every knot (the path's own derivatives) and the velocity limit binds
    dq, ddq = _joints(sc, p, plan.s)
    sd, sdd = np.asarray(plan.s_dot)[:, None], np.asarray(plan.s_ddot)[:, None]
    assert np.max(np.abs(dq) * sd / VMAX) <= 1 + 1e-9
    assert np.max(np.abs(dq * sdd + ddq * sd**2) / AMAX) <= 1 + 1e-6
    assert np.sum(np.abs(dq[:, 0]) * sd[:, 0] / VMAX[0] > 1 - 1e-9) >= 10  # the arc (about 20 knots)


def test_the_plan_switches_at_the_corner_where_q2_prime_vanishes(corner):
    """The switch point is the corner: s0 where q2'(s0) = 0 and s_dot = sqrt(amax_2 / |q2''(s0)|)
    (the plan's s_dot there within 1e-6); the plan never rises above that curve's corner."""
    from scipy.optimize import brentq

    sc, p, plans = _plans(corner)
    s0 = brentq(lambda s: float(_joints(sc, p, s)[0][0, 1]), 1.15, 1.25, xtol=1e-14)
    sd0 = float(np.sqrt(AMAX[1] / abs(_joints(sc, p, s0)[1][0, 1])))
    for plan in plans.values():
        sw = [w for w in plan.switches if abs(w.s - s0) < 1e-6]
        assert len(sw) == 1 and abs(sw[0].s_dot - sd0) <= 1e-6 * sd0, (plan.switches, s0, sd0)
        at = float(np.interp(s0, plan.s, plan.s_dot))
        assert abs(at - sd0) <= 1e-6 * sd0, (at, sd0)


def test_the_plan_through_the_corner_agrees_with_toppra(corner):
    pytest.importorskip("toppra")
    from test_limits_toppra import toppra_duration

    sc, p, plans = _plans(corner)
    theta = float(p.Theta)
    t = [toppra_duration(sc, p, START, GOAL, AMAX, theta, n, vmax=VMAX) for n in (1000, 2000, 4000)]
    assert max(t) - min(t) <= 1e-4 * t[-1], t  # converged in the grid (not first order here)
    assert abs(plans["paper"].duration - t[-1]) <= 1e-3 * t[-1], (plans["paper"].duration, t)
