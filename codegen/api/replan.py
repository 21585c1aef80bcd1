"""Replanning from a measured state through the Python API: cc_replan (runtime/cc_phase.h,
docs/integrator.md, "Replanning from a measured state") warm-started on a previous Plan.

    plan = sc.plan(c.start, c.goal, params=c.params)
    new = plan.replan(s_hat, sd_hat)        # the same goal, config, bounds and parameters

The new Plan has the previous plan's goal, cc_config, parameters, mode and bounds (nominal or
robust): cc_replan's promise is that these are the same as the previous plan's. Its knots start
at t = 0 at the measured state. Bad input is refused before any C runs, naming the argument: a
non-finite s or s_dot, s outside the plan's domain [s_min, s_max] (ValueError); a start whose
admissible set is empty (above the max-velocity curve) is cc_replan's START_INFEASIBLE (StatusError
naming the start), as any other failed plan is cc_replan's status."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from .native import StatusError

if TYPE_CHECKING:
    from .results import Plan

MAX_SWITCHES = 16  # CC_MAX_SWITCHES (cc_phase.h): the copy of prev's switches in work's top


def _start(plan: Plan, s: Any, s_dot: Any) -> tuple[float, float]:
    """(s, s_dot) as floats, finite and inside the plan's domain, else ValueError naming which."""
    vals = []
    for name, v in (("s", s), ("s_dot", s_dot)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) and not hasattr(v, "__float__"):
            raise ValueError(f"replan: {name} = {v!r} is not a real number")
        f = float(v)
        if not math.isfinite(f):
            raise ValueError(f"replan: {name} = {f!r} is not finite")
        vals.append(f)
    cfg = plan._keep[2]
    lo, hi = float(cfg.s_min), float(cfg.s_max)
    if not lo <= vals[0] <= hi:
        raise ValueError(f"replan: s = {vals[0]!r} is outside the plan's domain [{lo!r}, {hi!r}]")
    return vals[0], vals[1]


def replan(plan: Plan, s: float, s_dot: float = 0.0, check: bool = True, max_knots: int = 1 << 20) -> Plan:
    """cc_replan from (s, s_dot) to plan's goal, warm-started on plan (an OK Plan of Scene.plan or
    of an earlier replan): a new Plan. check: a failed plan raises StatusError (else it is
    returned, .ok False). Buffers as Scene.plan's (from 8192 knots, grown by 4 up to max_knots)."""
    from .results import Plan as _Plan, _plan_detail

    if not plan.ok or plan.goal is None or getattr(plan, "_res", None) is None:
        raise ValueError(f"replan: the previous plan is not of use ({plan.message}; a Plan of Scene.plan)")
    s0, sd0 = _start(plan, s, s_dot)
    sc, (ctx, p, cfg, robust) = plan._scene, plan._keep[:4]
    ffi, lib = sc.ffi, sc.lib
    bfn, bctx = (sc.fn("cc_bounds"), ctx) if robust is None else (lib.cc_robust_bounds, robust.ctx)
    g, gd = plan.goal
    res = ffi.new("cc_result *")
    cap = max(8192, 2 * plan._n)
    while True:
        wcap = 4 * cap + plan._n + MAX_SWITCHES
        traj, work = ffi.new("cc_knot[]", cap), ffi.new("cc_knot[]", wcap)
        st = lib.cc_replan(cfg, bfn, bctx, plan._traj, plan._n, plan._res, s0, sd0, g, gd, traj, cap, work, wcap, res)
        if st != 8 or 4 * cap > max_knots:
            break
        cap *= 4
    new = _Plan(sc, traj, int(res.n_knots) if st == 0 else 0, res, plan._keep)
    new.mode, new.start, new.goal = plan.mode, (s0, sd0), plan.goal
    if check and st != 0:
        raise StatusError("cc_replan", st, detail=_plan_detail(new))
    if new.ok and new.mode == "paper":
        sc._flag_backward_sliding(new, p)
    return new
