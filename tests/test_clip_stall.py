"""The clip stall of runtime/cc_track.c (issue 22): with cfg.clip on, fig4 with margins braking
to its goal against gravity, a world slower than the plan made the rate law slow the clock, the
time-scaled plan's s'' (sdd_p rate^2) then braked less than the least braking the bounds admit,
the clip slowed the clock further to meet the bound, and the rate ran to 0 at tau 1.928 of
1.98 s, short of the goal (where s'' > 0 is not admissible at rest). The clip now slows the clock
only where slowing moves sdd_p rate^2 towards the bound; elsewhere the tick reports BOUNDS."""

import math

import numpy as np
import pytest

import contactgen
from contactgen import simulate as sim
from contactgen.api.track import Tracker, TrackConfig

from test_c_controller import FIG4_MARGINS, GEN, SCENE


@pytest.fixture(scope="module")
def fig4():
    lib = contactgen.load(GEN)
    plan, info = sim.plan_case(SCENE, "fig4", generated=GEN, period=1e-3, **FIG4_MARGINS)
    return lib, plan, info


def _run(lib, plan, info, scale, clip):
    """The C controller against the world s_plan(sqrt(scale) t), which reaches the goal at
    T / sqrt(scale): (time of DONE or None, the least rate after 0.5 s, flags seen, ticks)."""
    K = np.column_stack([plan.t, plan.s, plan.sd, plan.sdd])
    T = plan.duration
    tk = Tracker(
        lib, K, params=info["params"], mode="consistent", config=TrackConfig(period=1e-3, rate_min=0.5, clip=clip)
    )
    least, seen = math.inf, set()
    for k in range(int(3 * T / 1e-3)):
        t = k * 1e-3
        r = tk.tick(float(np.interp(min(math.sqrt(scale) * t, T), plan.t, plan.s)), t, t)
        assert r.ok, (k, r.error)
        seen.update(r.flag_names)
        if r.has("DONE"):
            return t, least, seen
        if t > 0.5:
            least = min(least, r.rate)
    return None, least, seen


@pytest.mark.parametrize("scale", [0.95, 0.8])
def test_clip_does_not_stall_the_clock(fig4, scale):
    """Before the fix: no DONE in 3 plan durations, the rate 0 at tau 1.929 (0.95) and 1.809 (0.8).
    Now the clock ends with the world (within 1 %), as with clip off, and never stops."""
    lib, plan, info = fig4
    T_world = plan.duration / math.sqrt(scale)
    done, least, seen = _run(lib, plan, info, scale, clip=True)
    assert done is not None and abs(done - T_world) < 0.01 * T_world, (done, T_world)
    assert least > 0.5, least
    assert "BOUNDS" in seen  # the braking the clip leaves alone is reported, not silent
    done_off, _, _ = _run(lib, plan, info, scale, clip=False)
    assert abs(done - done_off) < 0.005 * T_world, (done, done_off)
