"""Plans of a generated scene as numpy arrays, for the MuJoCo rollouts
(codegen/simulate/, tests/test_simulate.py, examples/sim_figures.py,
bench/bench_sim.py).

Through contactgen's Python API (codegen/api/api.py: the one loader of the tests):
plans a case with cc_plan and resamples it with cc_resample at a control
period.  Margins are planned through the
runtime parameters: a friction margin delta plans with alpha - delta while
the simulator keeps the scene's alpha.

    P = planner("paper_pr")
    plan, info = P.plan("fig3", mode="paper", delta=0.05)
"""

import os

import numpy as np

from contactgen.api import api

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Plan:
    """A resampled plan: t, s, sd, sdd (m,) and q_r, q_r_dot, q_r_ddot (m, nq_r)."""

    def __init__(self, t, s, sd, sdd, q_r, q_r_dot, q_r_ddot):
        self.t, self.s, self.sd, self.sdd = (np.asarray(a, float) for a in (t, s, sd, sdd))
        self.q_r, self.q_r_dot, self.q_r_ddot = (np.asarray(a, float) for a in (q_r, q_r_dot, q_r_ddot))

    @property
    def duration(self):
        return float(self.t[-1])


class Planner:
    """Plans of one generated scene through contactgen's Python API (api.load of its generated C)."""

    def __init__(self, name, gdir=None):
        self.name = name
        self.sc = api.load(gdir or os.path.join(ROOT, "generated", name))
        self.nq_r = self.sc.sizes["NQ_R"]
        self.case_names = list(range(self.sc.ncases))

    def case(self, index, **overrides):
        """(params struct, start, goal) of case index, with field overrides."""
        c = self.sc.case(index)
        for k, v in overrides.items():
            setattr(c.params, k, float(v))
        return c.params, c.start, c.goal

    def params_dict(self, p):
        return self.sc.param_dict(p)

    def plan(
        self,
        index,
        mode="paper",
        delta=0.0,
        dt=1e-3,
        period=1e-3,
        overrides=None,
        plan_overrides=None,
        s_min=None,
        config=None,
    ):
        """Plan case index with the planner's alpha lowered by delta.  overrides
        change the scene (planner and simulator), plan_overrides only the
        planner's parameters, config cc_config fields (e.g. sdd_margin).  Returns (Plan or None, info dict: status,
        duration, switches, params of the plan, the scene's params of the case)."""
        p0, start, goal = self.case(index, **(overrides or {}))
        scene_params = self.params_dict(p0)
        p, _, _ = self.case(index, **(overrides or {}))
        p.alpha = p0.alpha - delta
        for k, v in (plan_overrides or {}).items():
            setattr(p, k, float(v))
        smin, smax = self.sc.range(p)
        # s_min: keep the plan above it (a retreat then brakes before it)
        lo = smin if s_min is None else max(smin, float(s_min))
        pl = self.sc.plan(start, goal, dt=dt, mode=mode, params=p, check=False, s_min=lo, s_max=smax, **(config or {}))
        info = dict(
            status=pl.status,
            params=self.params_dict(p),
            scene_params=scene_params,
            start=start,
            goal=goal,
            mode=mode,
            delta=delta,
            switches=[(w.kind, w.t, w.s, w.s_dot) for w in pl.switches],
        )
        if not pl.ok:
            return None, info
        info["duration"] = pl.duration
        r = pl.resample(period)
        return Plan(r.t, r.s, r.s_dot, r.s_ddot, r.q_r, r.q_r_dot, r.q_r_ddot), info

    def commands(self, p, t, s, sd, sdd):
        """A plan from given samples of s(t): the robot's commands by NAME_controls
        (for negative controls that no planner produced)."""
        c = self.sc.controls(np.asarray(s, float), np.asarray(sd, float), np.asarray(sdd, float), params=p)
        return Plan(t, s, sd, sdd, c.q_r, c.q_r_dot, c.q_r_ddot)

    def compressed(self, index, plan, factor, period=1e-3, params=None):
        """plan played factor times faster: s(factor t), resampled at period."""
        p = params if params is not None else self.case(index)[0]
        T = plan.duration / factor
        t = np.arange(0.0, T + 1e-12, period)
        if t[-1] < T - 1e-12:
            t = np.append(t, T)
        tau = np.minimum(t * factor, plan.duration)
        s = np.interp(tau, plan.t, plan.s)
        sd = np.interp(tau, plan.t, plan.sd) * factor
        sdd = np.interp(tau, plan.t, plan.sdd) * factor**2
        return self.commands(p, t, s, sd, sdd)

    def direct(self, index, duration, period=1e-3, params=None):
        """Rest to rest from the case's start to its goal by a quintic
        (minimum-jerk) s(t) of the given duration: pushed forward directly,
        whatever the bounds say."""
        p, start, goal = self.case(index)
        if params is not None:
            p = params
        t = np.arange(0.0, duration + 1e-12, period)
        tau = t / duration
        ds = goal[0] - start[0]
        s = start[0] + ds * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
        sd = ds * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
        sdd = ds * (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
        return self.commands(p, t, s, sd, sdd)


_PLANNERS = {}


def planner(name):
    if name not in _PLANNERS:
        _PLANNERS[name] = Planner(name)
    return _PLANNERS[name]


def case_index(P, name):
    """Index of a case by its name in the scene file."""
    from codegen.scene import scene as scene_mod

    sc = scene_mod.load(os.path.join(ROOT, "scenes", P.name + ".toml"))
    return [c.name for c in sc.cases].index(name)


# ------------------------------------------------ a planner with force bounds
def _curve(B, s, sd, dt, sign_t, pick, motion, stop, n_max=20000):
    """Integrate s'' = pick(B(s, sd, motion)) from (s, sd), forward (sign_t = +1) or
    backward (-1) in time, with a midpoint step, until stop(s, sd) or no s'' is
    feasible.  Returns arrays (s, sd, sdd) in the order integrated."""
    S, SD, SDD = [s], [sd], []
    for _ in range(n_max):
        iv = B(s, sd, motion)
        if iv is None or iv[0] > iv[1] + 1e-9:
            break
        a = pick(iv)
        sm, sdm = s + 0.5 * sign_t * dt * sd, sd + 0.5 * sign_t * dt * a
        ivm = B(sm, sdm, motion)
        if ivm is None or ivm[0] > ivm[1] + 1e-9:
            break
        am = pick(ivm)
        s, sd = s + sign_t * dt * sdm, sd + sign_t * dt * am
        SDD.append(am)
        S.append(s)
        SD.append(sd)
        if stop(s, sd):
            break
    SDD.append(SDD[-1] if SDD else 0.0)
    return np.array(S), np.array(SD), np.array(SDD)


def _cross(sa, sda, sb, sdb):
    """First index i of curve a (s, sd samples) where it crosses curve b
    (interpolated in s), or None."""
    order = np.argsort(sb)
    sb_, sdb_ = sb[order], sdb[order]
    inside = (sa >= sb_[0]) & (sa <= sb_[-1])
    diff = sda - np.interp(sa, sb_, sdb_)
    for i in range(1, len(sa)):
        if inside[i] and inside[i - 1] and np.sign(diff[i]) != np.sign(diff[i - 1]):
            return i
    return None


def force_bounded_plan(
    scene_file,
    generated,
    case,
    f_max,
    theta=None,
    dt=1e-3,
    period=1e-3,
    s_step=0.005,
    s_rest=None,
    margin=0.0,
    s_rest_max=None,
    f_min=None,
    delta=0.0,
):
    """A rest-to-rest plan of a case that must retreat first (fig4) from the rigid
    model's admissible s'' with every contact force bounded by f_max (N) and the
    consistent friction sense (codegen.simulate.rigid_sdd_interval): fall back at
    the least s'', brake at the greatest to rest at s_r, push forward at the
    greatest and brake at the least into the goal; s_r is the highest rest point
    from which the forward curve reaches the goal's braking curve (searched in
    steps of s_step below the start or from s_rest_max down, or s_rest alone); margin > 0 plans with
    lo + margin and hi - margin instead (the interval narrower than 2 margin:
    infeasible); f_min (contact -> N) and delta (rad) as in
    codegen.simulate.rigid_sdd_interval.  Not time-optimal in the generated
    runtime's sense (a Python phase-plane sketch of what the planner would need);
    the robot's commands from the generated NAME_controls.  Returns (Plan, info)
    or (None, info)."""
    from codegen.scene import scene as scene_mod
    from codegen import simulate as sim

    sc = scene_mod.load(scene_file)
    lib = api.load(generated)
    c = lib.case(case)
    G = sim.Geometry(sc, lib.param_dict(c.params))
    th = float(c.params.Theta) if theta is None else theta
    (s0, _), (sg, _) = c.start, c.goal
    smin, smax = lib.range(c.params)

    def B(s, sd, motion):
        if not smin <= s <= smax:
            return None
        m = motion if abs(sd) < 1e-12 else (1 if sd > 0 else -1)
        iv = sim.rigid_sdd_interval(G, s, sd, m, f_max=f_max, theta=th, f_min=f_min, delta=delta)
        if iv is None or iv[1] - iv[0] < 2 * margin:
            return None
        return iv[0] + margin, iv[1] - margin

    lo, hi = (lambda iv: iv[0]), (lambda iv: iv[1])
    fall = _curve(B, s0, 0.0, dt, +1, lo, -1, lambda s, sd: sd >= 0 or s <= smin + 1e-6)
    goal = _curve(B, sg, 0.0, dt, -1, lo, +1, lambda s, sd: s <= smin + 1e-6 or sd <= 0)
    info = dict(f_max=f_max, theta=th, tried=[])
    best = None
    s_r = (s0 - s_step if s_rest_max is None else float(s_rest_max)) if s_rest is None else float(s_rest)
    while s_r > max(smin, float(fall[0].min())):
        up = _curve(B, s_r, 0.0, dt, +1, hi, +1, lambda s, sd: sd <= 0 or s >= sg)
        i = _cross(up[0], up[1], goal[0], goal[1])
        info["tried"].append((round(s_r, 4), i is not None))
        if i is not None:
            brake = _curve(B, s_r, 0.0, dt, -1, hi, -1, lambda s, sd: s >= s0 or sd >= 0)
            j = _cross(fall[0], fall[1], brake[0], brake[1])
            if j is not None:
                best = (s_r, up, i, brake, j)
                break
        if s_rest is not None:
            break
        s_r -= s_step
    if best is None:
        return None, info
    s_r, up, i, brake, j = best
    # the pieces in time order: fall[:j], brake reversed from the crossing, up[:i], goal reversed
    kb = _cross(brake[0], brake[1], fall[0], fall[1]) or len(brake[0]) - 1
    kg = _cross(goal[0], goal[1], up[0], up[1]) or len(goal[0]) - 1
    pieces = [
        (fall[0][:j], fall[1][:j], fall[2][:j]),
        (brake[0][:kb][::-1], brake[1][:kb][::-1], brake[2][:kb][::-1]),
        (up[0][1:i], up[1][1:i], up[2][1:i]),
        (goal[0][:kg][::-1], goal[1][:kg][::-1], goal[2][:kg][::-1]),
    ]
    s = np.concatenate([p[0] for p in pieces])
    sd = np.concatenate([p[1] for p in pieces])
    sdd = np.concatenate([p[2] for p in pieces])
    t_knots = np.arange(len(s)) * dt
    t = np.arange(0.0, t_knots[-1] + 1e-12, period)
    si, sdi, sddi = (np.interp(t, t_knots, x) for x in (s, sd, sdd))
    ctl = lib.controls(si, sdi, sddi, params=c.params)
    info.update(s_rest=s_r, duration=float(t[-1]), scene_params=lib.param_dict(c.params))
    return Plan(t, si, sdi, sddi, ctl.q_r, ctl.q_r_dot, ctl.q_r_ddot), info
