"""Issue 21 item 4 (the status part): an empty admissible set at the start is its own
status, CC_START_INFEASIBLE (15), reported by cc_plan before any search; likewise at the
goal, CC_GOAL_INFEASIBLE (16). Before, such a start ran the whole search and ended in
CC_NO_RETREAT ("no backward start reaches the goal").

The emptiness is cross-checked by the independent LP of tests/reference.py (the object's
Newton-Euler equations, scipy's HiGHS), never by the C itself. At rest the set is the one
at s_dot = 0 itself: in the consistent mode the union of backward sliding, sticking and
forward sliding, so a static equilibrium (s'' = 0 admissible, both one-sided limits empty)
is not an infeasible start (a synthetic callback below).
"""

import math

import pytest

import cload
import reference as R
from contactgen.api import api

START_INFEASIBLE, GOAL_INFEASIBLE, NO_RETREAT = 15, 16, 12
FIG4 = 1  # paper_pr's case 1 (Fig 4): start theta = pi/3, goal pi/2, both at rest
SD_ABOVE_MVC = 8.0  # above the maximum-velocity curve at both ends (the LP below says so)
S_GOAL = 1.4  # a goal inside the range (at pi/2 the slip at A vanishes: the LP's direction is ambiguous)


@pytest.fixture(scope="module")
def fig4():
    lib = cload.require("paper_pr")
    sc = api.load(cload.GENERATED / "paper_pr")
    c = sc.case(FIG4)
    data = cload.scene_data("paper_pr")
    model = R.Model(data, R.case_values(data, data["case"][FIG4]))
    p = lib.case(FIG4)[1]
    s0, s1 = lib.range(p)[1:]
    return sc, c, model, lib.qfun(p), (s0, s1)


def _lp_empty(fig, s, sd, mode):
    _, _, model, qf, (s0, s1) = fig
    ref = R.bounds(R.path_point(model, qf, s, s0, s1), sd, mode)
    assert not ref.ambiguous
    return not ref.feasible


def test_status_names_follow_the_header():
    assert api.STATUS_NAMES[START_INFEASIBLE] == "START_INFEASIBLE"
    assert api.STATUS_NAMES[GOAL_INFEASIBLE] == "GOAL_INFEASIBLE"
    # the last code (fuzz/fuzz_runtime.c's known())
    assert max(api.STATUS_NAMES) == 17 and api.STATUS_NAMES[17] == "BUDGET"


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_a_start_above_the_mvc_is_start_infeasible_not_no_retreat(fig4, mode):
    sc, c, _, _, _ = fig4
    start = (c.start[0], SD_ABOVE_MVC)
    assert _lp_empty(fig4, *start, mode), "the reference must say the set at the start is empty"
    pl = sc.plan(start, c.goal, dt=5e-3, mode=mode, params=c.params, check=False)
    assert pl.status == START_INFEASIBLE != NO_RETREAT, pl.message
    assert (pl.fail_s, pl.fail_sd) == start and pl.n_knots == 0 and pl.phase_name == "NONE"
    assert pl.cb_status == 1  # the callback's INFEASIBLE decided it
    with pytest.raises(api.StatusError) as e:
        sc.plan(start, c.goal, dt=5e-3, mode=mode, params=c.params)
    assert e.value.status_name == "START_INFEASIBLE"
    assert f"the start (s={start[0]!r}, s_dot={start[1]!r}) is infeasible: the admissible set of s'' is empty" in str(
        e.value
    )


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_a_goal_above_the_mvc_is_goal_infeasible_and_the_start_comes_first(fig4, mode):
    sc, c, _, _, _ = fig4
    goal = (S_GOAL, SD_ABOVE_MVC)
    assert _lp_empty(fig4, *goal, mode)
    pl = sc.plan(c.start, goal, dt=5e-3, mode=mode, params=c.params, check=False)
    assert pl.status == GOAL_INFEASIBLE, pl.message
    assert (pl.fail_s, pl.fail_sd) == goal
    assert "the goal (s=" in pl.message and "is infeasible" in pl.message
    # both ends empty: the start is reported
    pl = sc.plan((c.start[0], SD_ABOVE_MVC), goal, dt=5e-3, mode=mode, params=c.params, check=False)
    assert pl.status == START_INFEASIBLE, pl.message


def test_a_goal_below_the_start_is_checked_in_the_callback_s_own_variables(fig4):
    """The mirrored plan (goal below the start) asks the callback at (s, s_dot) as given."""
    sc, c, _, _, _ = fig4
    start = (S_GOAL, -SD_ABOVE_MVC)
    assert _lp_empty(fig4, *start, "consistent")
    pl = sc.plan(start, c.start, dt=5e-3, mode="consistent", params=c.params, check=False)
    assert pl.status == START_INFEASIBLE and (pl.fail_s, pl.fail_sd) == start, pl.message


def test_a_feasible_start_plans_as_before(fig4):
    """The check adds two callback calls and changes nothing else (the fig4 durations of
    docs/integrator.md's table at dt = 1 ms)."""
    sc, c, _, _, _ = fig4
    for mode, dur in (("paper", 0.7155), ("consistent", 1.0528)):
        pl = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=c.params)
        assert abs(pl.duration - dur) < 5e-4, (mode, pl.duration)


STATIC_C = r"""
#include "cc_phase.h"
/* the admissible set: {0} at rest exactly (a static equilibrium), empty at any s_dot != 0
 * (the one-sided limits at rest included); or, with ctx != 0, empty everywhere */
int static_only(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    (void)s;
    *n = 0;
    if (ctx != 0 || sd != 0.0) return CC_INFEASIBLE;
    lohi[0][0] = 0.0; lohi[0][1] = 0.0; *n = 1;
    return CC_OK;
}
"""


def test_a_static_equilibrium_at_rest_is_not_an_infeasible_start(tmp_path):
    rt = cload.ROOT / "runtime"
    src = tmp_path / "static_only.c"
    src.write_text(STATIC_C)
    so = api.compile_shared([src] + sorted(rt.glob("cc_phase*.c")), [rt], out_dir=tmp_path, stem="static_only")
    L = api.Library(
        so,
        api.header_cdef([rt / "cc_phase.h"]) + "int static_only(const void *, double, double, double (*)[2], int *);",
    )
    ffi, lib = L.ffi, L.lib
    cfg, res = ffi.new("cc_config *"), ffi.new("cc_result *")
    assert lib.cc_config_default(cfg, 0.0, 1.0, 1e-2) == 0
    traj, work = ffi.new("cc_knot[]", 1000), ffi.new("cc_knot[]", 4000)
    fn = ffi.cast("cc_bounds_fn", lib.static_only)
    st = lib.cc_plan(cfg, fn, ffi.NULL, 0.2, 0.0, 0.8, 0.0, traj, 1000, work, 4000, res)
    assert st not in (START_INFEASIBLE, GOAL_INFEASIBLE, 0), st  # it cannot move, but it may stand
    st = lib.cc_plan(cfg, fn, ffi.cast("void *", 1), 0.2, 0.0, 0.8, 0.0, traj, 1000, work, 4000, res)
    assert st == START_INFEASIBLE and res.fail_s == 0.2 and res.fail_sd == 0.0
    assert ffi.string(lib.cc_status_str(st)).decode().startswith("the admissible set at the start is empty")
    assert math.isfinite(res.fail_s)
