"""Re-timing a plan's push start around its rest inside the generated bounds (docs/simulation.md,
"The push's start")."""

import math

import numpy as np

from ..scene import scene as scene_mod


# ------------------------------------------- re-timing the push's start (around the rest)
def _retime_error(msg):
    """a re-timing that does not exist (like a plan that fails: api.ContactgenError)"""
    from ..api.api import ContactgenError

    return ContactgenError(msg)


def _admissible(lib, p, mode, s, sd):
    """(intervals [(lo, hi), ...]) of the generated bounds at one state"""
    b = lib.bounds(np.array([float(s)]), np.array([float(sd)]), mode=mode, params=p)
    n = int(b.n[0])
    return [(float(b.lo[0, j]), float(b.hi[0, j])) for j in range(n)]


def _clip_into(a, iv):
    """a clipped into the interval of iv that holds it, else the nearest endpoint (None: empty)"""
    best = None
    for lo, hi in iv:
        c = min(max(a, lo), hi)
        if best is None or abs(c - a) < abs(best - a):
            best = c
    return best


def _ramped_brake(lib, p, mode, k0, jerk, h, a_cap=math.inf, max_time=1.0):
    """From the coast's knot k0 = (t, s, sd, sdd) (sd < 0, moving back), s'' rises at most
    `jerk` per second from k0's s'' and stays inside the generated bounds (clipped into
    them at every knot) until s_dot reaches 0.  s'' linear between knots (the planner's
    and cc_eval's convention), knots every h.  Returns the knots (t, s, sd, sdd) up to the
    rest (its s_dot exactly 0)."""
    t, s, sd, a = map(float, k0)
    a0, t0 = a, t
    out = [(t, s, sd, a)]
    while t - t0 < max_time:
        a_t = min(a0 + jerk * (t + h - t0), a_cap)
        a1 = a
        for _ in range(3):  # the next knot's s'' at its own state
            s1, sd1 = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2
            iv = _admissible(lib, p, mode, s1, sd1)
            if not iv:
                raise _retime_error(f"soft brake: no admissible s'' at s = {s1}, s_dot = {sd1}")
            a1 = _clip_into(a_t, iv)
        s1, sd1 = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2
        if sd1 >= 0.0:  # the rest within this step: sd(x) = sd + a x + (a1 - a) x^2 / (2 h) = 0
            c2, c1, c0 = (a1 - a) / (2 * h), a, sd
            if abs(c2) < 1e-12:
                x = -c0 / c1
            else:
                disc = math.sqrt(max(c1 * c1 - 4 * c2 * c0, 0.0))
                roots = [r for r in ((-c1 + disc) / (2 * c2), (-c1 - disc) / (2 * c2)) if 0 <= r <= h * (1 + 1e-9)]
                x = min(roots)
            ax = a + (a1 - a) * x / h
            sx = s + sd * x + a * x * x / 2 + (a1 - a) * x**3 / (6 * h)
            out.append((t + x, sx, 0.0, ax))
            return np.array(out)
        t, s, sd, a = t + h, s1, sd1, a1
        out.append((t, s, sd, a))
    raise _retime_error("soft brake: no rest within max_time")


def soft_brake(lib, p, mode, pl, ramp, goal, h=1e-4, dt=1e-3, sdd_cap=math.inf):
    """Re-time a plan's retreat brake (RETREAT_BRAKE ... REST) with s'' rising at a bounded
    rate instead of jumping to the brake bound: the jerk is (brake bound - coast's s'') /
    ramp at the plan's own switch.  The ramp starts earlier on the coast, chosen (bisection)
    so that the re-timed rest is at the plan's rest or at most 1e-6 below it; the push is
    planned again from that rest (lib.plan).  Returns (knots (n, 4), info)."""
    sw = {w.name: w for w in pl.switches}
    if "RETREAT_BRAKE" not in sw or "REST" not in sw:
        raise ValueError("soft brake: the plan has no retreat brake and rest")
    tb, tr, s_rest = sw["RETREAT_BRAKE"].t, sw["REST"].t, sw["REST"].s
    K = np.stack([pl.t, pl.s, pl.s_dot, pl.s_ddot], axis=1)

    ib = int(np.flatnonzero(K[:, 0] >= tb)[0])  # the switch's first knot (the coast's s'')

    def coast(ta):
        if ta >= K[ib, 0]:
            return tuple(K[ib])
        s, sd, a = (float(v) for v in pl.at(ta))
        return (ta, s, sd, a)

    kb = coast(tb)
    iv = _admissible(lib, p, mode, kb[1], kb[2])
    jerk = (max(hi for _, hi in iv) - kb[3]) / ramp

    def rest_of(ta):
        B = _ramped_brake(lib, p, mode, coast(ta), jerk, h, a_cap=sdd_cap)
        return B, B[-1, 1]

    B = _brake_start(rest_of, tb, float(pl.t[0]), ramp, s_rest)
    ta = B[0, 0]
    push = lib.plan((float(B[-1, 1]), 0.0), goal, dt=dt, mode=mode, params=p)
    P = np.stack([push.t, push.s, push.s_dot, push.s_ddot], axis=1)
    P[:, 0] += B[-1, 0] - P[0, 0]
    knots = np.concatenate([K[K[:, 0] < ta], B, P])
    info = dict(
        t0=float(ta),
        t1=float(B[-1, 0]),
        jerk=float(jerk),
        rest_t=float(B[-1, 0]),
        rest_s=float(B[-1, 1]),
        plan_rest_t=float(tr),
        plan_rest_s=float(s_rest),
        push_switches=[(w.name, w.t, w.s, w.s_dot) for w in push.switches],
        duration=float(knots[-1, 0] - knots[0, 0]),
    )
    return knots, info


def _brake_start(rest_of, tb, t_first, ramp, s_rest):
    """soft_brake's ramp start on the coast: the latest whose brake (rest_of(ta): knots, rest's s)
    rests at s_rest or at most 1e-6 below it (bracketed back from the plan's switch tb in
    doubling steps, then bisection); returns that brake's knots"""
    hi_t, lo_t = tb, None  # hi_t: rests below s_rest; lo_t: above
    B, sr = rest_of(tb)
    if sr > s_rest:
        raise _retime_error("soft brake: the ramp from the plan's switch rests above the plan's rest")
    step = ramp
    while True:
        ta = tb - step
        if ta <= t_first:
            raise _retime_error("soft brake: the coast is too short for the ramp")
        B2, sr2 = rest_of(ta)
        if sr2 > s_rest:
            lo_t = ta
            break
        hi_t, B, sr = ta, B2, sr2
        step *= 2
    for _ in range(60):
        if s_rest - sr <= 1e-6:
            break
        mid = 0.5 * (lo_t + hi_t)
        B2, sr2 = rest_of(mid)
        if sr2 > s_rest:
            lo_t = mid
        else:
            hi_t, B, sr = mid, B2, sr2
    return B


def ramped_push(lib, p, mode, K, rest, f0, length, goal, h=1e-4, dt=1e-3):
    """Re-plan a plan's push after its rest (REST) with a ramped force cap: from the rest,
    s'' on the upper end of the generated bounds with margin_fmax = f0 + (f_max - f0)
    (s - s_rest) / length (f_max: the plan's own cap), knots every h, until s_rest + length;
    from there the planner again (lib.plan from that state, the plan's own cap).  Every
    knot is inside the bounds of a cap <= the plan's, so inside the plan's bounds.
    K: the plan's knots (n, 4) (t, s, sd, sdd), rest: its rest (t, s).
    Returns (knots (n, 4), info)."""
    tr, s_rest = map(float, rest)
    d = lib.param_dict(p)
    f_max = d[scene_mod.MARGIN_PREFIX + "fmax"]
    if not (0 < f0 < f_max < math.inf):
        raise ValueError(f"ramped push: f0 = {f0} must lie in (0, the plan's cap {f_max})")
    pc = {}

    def upper(s, sd):
        cap = f0 + (f_max - f0) * min(max((s - s_rest) / length, 0.0), 1.0)
        key = round(cap, 9)
        if key not in pc:
            pc[key] = lib.params(**dict(d, **{scene_mod.MARGIN_PREFIX + "fmax": cap}))
        iv = _admissible(lib, pc[key], mode, s, sd)
        if not iv:
            raise _retime_error(f"ramped push: no admissible s'' at s = {s}, s_dot = {sd} (cap {cap} N)")
        return iv[-1][1]

    ir = int(np.flatnonzero((K[:, 0] >= tr) & (K[:, 2] == 0.0))[0])  # the rest's knot(s)
    t, s, sd = K[ir, 0], K[ir, 1], 0.0
    a = upper(s, 1e-9)
    if not a > 0:  # the wedged block: below some cap the fingertip cannot start it forward
        raise _retime_error(f"ramped push: at {f0:g} N the greatest s'' at the rest is {a:.3g} <= 0")
    R = [(t, s, sd, a)]
    while s < s_rest + length:
        a1 = a
        for _ in range(3):
            s1, sd1 = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2
            if not sd1 > 0:  # stalled: the bounds of the backward motion would apply
                raise _retime_error(f"ramped push: the block stops at s = {s1} under the ramped cap")
            a1 = upper(s1, sd1)
        s, sd, t, a = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2, t + h, a1
        R.append((t, s, sd, a))
        if t - K[ir, 0] > 5.0:
            raise _retime_error("ramped push: no progress")
    R = np.array(R)
    push = lib.plan((float(s), float(sd)), goal, dt=dt, mode=mode, params=p)
    P = np.stack([push.t, push.s, push.s_dot, push.s_ddot], axis=1)
    P[:, 0] += R[-1, 0] - P[0, 0]
    knots = np.concatenate([K[: ir + 1], R, P[1:] if P[0, 1] == R[-1, 1] else P])
    info = dict(
        t0=float(tr),
        t1=float(R[-1, 0]),
        f0=float(f0),
        length=float(length),
        rest_t=float(tr),
        rest_s=float(s_rest),
        f_max=float(f_max),
        push_switches=[(w.name, w.t, w.s, w.s_dot) for w in push.switches],
        duration=float(knots[-1, 0] - knots[0, 0]),
    )
    return knots, info
