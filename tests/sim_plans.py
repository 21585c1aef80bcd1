"""Plans of a generated scene as numpy arrays, for the MuJoCo rollouts
(codegen/simulate.py, tests/test_simulate.py, examples/sim_figures.py,
bench/bench_sim.py).

Through contactgen's Python API (codegen/api.py: the one loader of the tests):
plans a case with cc_plan and resamples it with cc_resample at a control
period.  Margins are planned through the
runtime parameters: a friction margin delta plans with alpha - delta while
the simulator keeps the scene's alpha.

    P = planner("paper_pr")
    plan, info = P.plan("fig3", mode="paper", delta=0.05)
"""
import os

import numpy as np

from contactgen import api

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

    def plan(self, index, mode="paper", delta=0.0, dt=1e-3, period=1e-3, overrides=None,
             plan_overrides=None, s_min=None):
        """Plan case index with the planner's alpha lowered by delta.  overrides
        change the scene (planner and simulator), plan_overrides only the
        planner's parameters.  Returns (Plan or None, info dict: status,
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
        pl = self.sc.plan(start, goal, dt=dt, mode=mode, params=p, check=False, s_min=lo, s_max=smax)
        info = dict(status=pl.status, params=self.params_dict(p), scene_params=scene_params,
                    start=start, goal=goal, mode=mode, delta=delta,
                    switches=[(w.kind, w.t, w.s, w.s_dot) for w in pl.switches])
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
        sdd = np.interp(tau, plan.t, plan.sdd) * factor ** 2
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
    from codegen import scene as scene_mod
    sc = scene_mod.load(os.path.join(ROOT, "scenes", P.name + ".toml"))
    return [c.name for c in sc.cases].index(name)
