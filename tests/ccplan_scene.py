"""cc_plan on any generated scene through its NAME_cc_bounds adaptor (cffi).

    P = ScenePlanner("paper_rr")
    st, res, arr = P.plan(params, "paper", s0, sg, dt=1e-3, **cfg_fields)
    P.calls                      # bounds calls of that plan

The runtime and the scene's C are compiled together into build/tests/<scene>/ by
contactgen's API (compile, declare from the headers, open: one loader).
Used by tests/test_mintime.py to compare cc_plan with the independent
minimum-time reference on scenes other than paper_pr.
"""

import numpy as np

import cload
from contactgen.api import api

RUNTIME = cload.ROOT / "runtime"


# A bounds callback that counts its calls (ctx: the scene's cc ctx and a
# counter), for the cost of a plan in bounds calls.
COUNT_C = r"""
#include "{name}.h"
typedef struct {{ const {name}_cc_ctx *inner; long *calls; }} {name}_count_ctx;
int {name}_count_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{{
    const {name}_count_ctx *c = (const {name}_count_ctx *)ctx;
    ++*c->calls;
    return {name}_cc_bounds(c->inner, s, sd, lohi, n);
}}
"""


class ScenePlanner:
    def __init__(self, scene, runtime=None):
        self.scene = scene
        self.sc = cload.load(scene)
        c, h = cload.sources(scene)
        rdir = RUNTIME if runtime is None else runtime
        rt = sorted(rdir.glob("cc_*.c"))
        count_c = COUNT_C.format(name=scene)
        out = cload.BUILD / scene
        cnt = cload.source_file(out, f"count_{scene}", count_c)
        so = api.compile_shared([c, cnt] + rt, [c.parent, rdir], out_dir=out, stem=f"libccplan_{scene}")
        cdef = (
            api.header_cdef([rdir / "cc_phase.h", h])
            + f"""
typedef struct {{ const {scene}_cc_ctx *inner; long *calls; }} {scene}_count_ctx;
int {scene}_count_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);"""
        )
        L = api.Library(so, cdef)
        self.ffi, self.lib = L.ffi, L.lib
        self.bounds_fn = getattr(self.lib, f"{scene}_cc_bounds")

    def params(self, p_cload):
        p = self.ffi.new(f"{self.scene}_params *")
        for k in self.sc.param_names:
            setattr(p, k, float(getattr(p_cload, k)))
        return p

    def plan(self, p_cload, mode, s0, sg, dt=1e-3, sd0=0.0, sdg=0.0, cap=400000, **cfg_fields):
        ffi, lib = self.ffi, self.lib
        p = self.params(p_cload)
        ctx = ffi.new(f"{self.scene}_cc_ctx *")
        ctx.p = p
        ctx.mode = self.sc.modes[mode]
        calls = ffi.new("long *")
        cctx = ffi.new(f"{self.scene}_count_ctx *")
        cctx.inner = ctx
        cctx.calls = calls
        st, smin, smax = self.sc.range(p_cload)
        cfg = ffi.new("cc_config *")
        assert lib.cc_config_default(cfg, smin, smax, dt) == 0
        for k, v in cfg_fields.items():
            setattr(cfg, k, v)
        traj = ffi.new("cc_knot[]", cap)
        work = ffi.new("cc_knot[]", 2 * cap)
        res = ffi.new("cc_result *")
        st = lib.cc_plan(
            cfg, getattr(lib, f"{self.scene}_count_bounds"), cctx, s0, sd0, sg, sdg, traj, cap, work, 2 * cap, res
        )
        self.calls = calls[0]
        arr = None
        if st == 0:
            arr = np.array([[traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd] for i in range(res.n_knots)])
        return st, res, arr
