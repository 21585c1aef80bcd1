"""Plans of a generated scene as numpy arrays, for the MuJoCo rollouts
(codegen/simulate.py, tests/test_simulate.py, examples/sim_figures.py,
bench/bench_sim.py).

Until the Python API exists this builds runtime/cc_phase.c, the scene's
generated C and a five-line adaptor (the harness's, with the scene's prefix)
into one shared library via cffi, plans a case with cc_plan and resamples it
with cc_resample at a control period.  Margins are planned through the
runtime parameters: a friction margin delta plans with alpha - delta while
the simulator keeps the scene's alpha.

    P = planner("paper_pr")
    plan, info = P.plan("fig3", mode="paper", delta=0.05)
"""
import hashlib
import math
import os
import subprocess
import tempfile

import cffi
import numpy as np

from cload import _cdef

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNTIME = os.path.join(ROOT, "runtime")
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-pedantic", "-Werror"]

ADAPTOR = r"""
#include "@NAME@.h"
#include "cc_phase.h"
typedef struct { const @NAME@_params *p; int mode; } sp_ctx;
int sp_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const sp_ctx *c = (const sp_ctx *)ctx;
    @NAME@_interval iv[@UP@_MAX_INTERVALS]; int i, st;
    st = @NAME@_bounds(c->p, c->mode, s, sd, iv, n);
    for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = iv[i].lo; lohi[i][1] = iv[i].hi; }
    return st;
}
int sp_controls(const void *ctx, double s, double sd, double sdd, double *qr, double *dqr, double *ddqr)
{
    const sp_ctx *c = (const sp_ctx *)ctx;
    return @NAME@_controls(c->p, s, sd, sdd, qr, dqr, ddqr);
}
"""

MODES = {"paper": 0, "consistent": 1}


class Plan:
    """A resampled plan: t, s, sd, sdd (m,) and q_r, q_r_dot, q_r_ddot (m, nq_r)."""

    def __init__(self, t, s, sd, sdd, q_r, q_r_dot, q_r_ddot):
        self.t, self.s, self.sd, self.sdd = (np.asarray(a, float) for a in (t, s, sd, sdd))
        self.q_r, self.q_r_dot, self.q_r_ddot = (np.asarray(a, float) for a in (q_r, q_r_dot, q_r_ddot))

    @property
    def duration(self):
        return float(self.t[-1])


class Planner:
    def __init__(self, name, gdir=None):
        self.name = name
        gdir = gdir or os.path.join(ROOT, "generated", name)
        hdr = open(os.path.join(gdir, name + ".h")).read()
        csrc = open(os.path.join(gdir, name + ".c")).read()
        adaptor = ADAPTOR.replace("@NAME@", name).replace("@UP@", name.upper())
        self.ffi = cffi.FFI()
        self.ffi.cdef(_cdef(open(os.path.join(RUNTIME, "cc_phase.h")).read()))
        self.ffi.cdef(_cdef(hdr) + "typedef struct { const %s_params *p; int mode; } sp_ctx;\n"
                      "int sp_bounds(const void *, double, double, double (*)[2], int *);\n"
                      "int sp_controls(const void *, double, double, double, double *, double *, double *);\n"
                      % name)
        rt = open(os.path.join(RUNTIME, "cc_phase.c")).read()
        h = hashlib.sha1((hdr + csrc + adaptor + rt).encode()).hexdigest()[:16]
        bdir = os.path.join(tempfile.gettempdir(), "sim_plans_%s_%s" % (name, h))
        so = os.path.join(bdir, "libplan.so")
        if not os.path.exists(so):
            os.makedirs(bdir, exist_ok=True)
            ad = os.path.join(bdir, "adaptor.c")
            open(ad, "w").write(adaptor)
            tmp = so + ".%d.tmp" % os.getpid()
            subprocess.run(["gcc"] + CFLAGS + ["-I", RUNTIME, "-I", gdir, ad,
                                               os.path.join(RUNTIME, "cc_phase.c"),
                                               os.path.join(gdir, name + ".c"), "-o", tmp, "-lm"],
                           check=True, capture_output=True, text=True)
            os.replace(tmp, so)
        self.lib = self.ffi.dlopen(so)
        self.fn = lambda f: getattr(self.lib, name + "_" + f)
        self.nq_r = self._macro(hdr, "NQ_R")
        self.case_names = []
        i = 0
        while True:
            p = self.ffi.new(name + "_params *")
            a, b = self.ffi.new("double[2]"), self.ffi.new("double[2]")
            if self.fn("case")(i, p, a, b) != 0:
                break
            self.case_names.append(i)
            i += 1

    def _macro(self, hdr, key):
        import re
        return int(re.search(r"#define %s_%s\s+(\d+)" % (self.name.upper(), key), hdr).group(1))

    def case(self, index, **overrides):
        """(params struct, start, goal) of case index, with field overrides."""
        ffi = self.ffi
        p = ffi.new(self.name + "_params *")
        a, b = ffi.new("double[2]"), ffi.new("double[2]")
        st = self.fn("case")(index, p, a, b)
        assert st == 0, st
        for k, v in overrides.items():
            setattr(p, k, float(v))
        return p, (a[0], a[1]), (b[0], b[1])

    def params_dict(self, p):
        return {k: float(getattr(p, k)) for k, _ in self.ffi.typeof(self.name + "_params").fields}

    def plan(self, index, mode="paper", delta=0.0, dt=1e-3, period=1e-3, overrides=None,
             plan_overrides=None, s_min=None):
        """Plan case index with the planner's alpha lowered by delta.  overrides
        change the scene (planner and simulator), plan_overrides only the
        planner's parameters.  Returns (Plan or None, info dict: status,
        duration, switches, params of the plan, the scene's params of the case)."""
        ffi, lib = self.ffi, self.lib
        p0, start, goal = self.case(index, **(overrides or {}))
        scene_params = self.params_dict(p0)
        p, _, _ = self.case(index, **(overrides or {}))
        p.alpha = p0.alpha - delta
        for k, v in (plan_overrides or {}).items():
            setattr(p, k, float(v))
        smin, smax = ffi.new("double *"), ffi.new("double *")
        assert self.fn("range")(p, smin, smax) == 0
        cfg = ffi.new("cc_config *")
        # s_min: keep the plan above it (a retreat then brakes before it)
        lo = smin[0] if s_min is None else max(smin[0], float(s_min))
        assert lib.cc_config_default(cfg, lo, smax[0], dt) == 0
        ctx = ffi.new("sp_ctx *")
        ctx.p, ctx.mode = p, MODES[mode]
        cap, wcap = 200000, 400000
        traj, work = ffi.new("cc_knot[]", cap), ffi.new("cc_knot[]", wcap)
        res = ffi.new("cc_result *")
        st = lib.cc_plan(cfg, lib.sp_bounds, ctx, start[0], start[1], goal[0], goal[1],
                         traj, cap, work, wcap, res)
        info = dict(status=st, params=self.params_dict(p), scene_params=scene_params,
                    start=start, goal=goal, mode=mode, delta=delta,
                    switches=[(res.sw[i].kind, res.sw[i].t, res.sw[i].s, res.sw[i].sd)
                              for i in range(res.n_switch)])
        if st != 0:
            return None, info
        info["duration"] = res.duration
        plan = self.resample(traj, res.n_knots, period, p)
        self._keep = (p, ctx)
        return plan, info

    def resample(self, traj, n, period, p):
        ffi, lib = self.ffi, self.lib
        nr = self.nq_r
        cap = int(math.ceil(traj[n - 1].t / period)) + 4
        smp = ffi.new("cc_knot[]", cap)
        qr, dqr, ddqr = (ffi.new("double[]", cap * nr) for _ in range(3))
        ns = ffi.new("int *")
        ctx = ffi.new("sp_ctx *")
        ctx.p, ctx.mode = p, 0
        st = lib.cc_resample(traj, n, period, lib.sp_controls, ctx, nr, smp, qr, dqr, ddqr, cap, ns)
        assert st == 0, st
        m = ns[0]
        S = np.array([[smp[i].t, smp[i].s, smp[i].sd, smp[i].sdd] for i in range(m)])
        Q = [np.frombuffer(ffi.buffer(a, 8 * m * nr), dtype=np.float64).reshape(m, nr).copy()
             for a in (qr, dqr, ddqr)]
        return Plan(S[:, 0], S[:, 1], S[:, 2], S[:, 3], *Q)

    def commands(self, p, t, s, sd, sdd):
        """A plan from given samples of s(t): the robot's commands by NAME_controls
        (for negative controls that no planner produced)."""
        nr = self.nq_r
        qr, dqr, ddqr = (self.ffi.new("double[%d]" % nr) for _ in range(3))
        Q = np.zeros((3, len(t), nr))
        for k in range(len(t)):
            st = self.fn("controls")(p, float(s[k]), float(sd[k]), float(sdd[k]), qr, dqr, ddqr)
            assert st == 0, (st, s[k])
            for j in range(nr):
                Q[0, k, j], Q[1, k, j], Q[2, k, j] = qr[j], dqr[j], ddqr[j]
        return Plan(t, s, sd, sdd, Q[0], Q[1], Q[2])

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
