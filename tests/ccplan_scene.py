"""cc_plan on any generated scene through its NAME_cc_bounds adaptor (cffi).

    P = ScenePlanner("paper_rr")
    st, res, arr = P.plan(params, "paper", s0, sg, dt=1e-3, **cfg_fields)
    P.calls                      # bounds calls of that plan

The runtime and the scene's C are compiled together into build/tests/<scene>/.
Used by tests/test_mintime.py to compare cc_plan with the independent
minimum-time reference on scenes other than paper_pr.
"""
import hashlib
import os
import subprocess
import tempfile

import numpy as np
from cffi import FFI

import cload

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
        hdrs = sorted(rdir.glob("cc_*.h"))
        count_c = COUNT_C.format(name=scene)
        blob = b"".join(p.read_bytes() for p in [c, h] + rt + hdrs) + count_c.encode()
        digest = hashlib.sha1(blob + " ".join(cload.CFLAGS).encode()).hexdigest()[:16]
        out = cload.BUILD / scene
        out.mkdir(parents=True, exist_ok=True)
        so = out / f"libccplan_{scene}-{digest}.so"
        if not so.exists():
            fd, tmp = tempfile.mkstemp(suffix=".so", dir=out)
            os.close(fd)
            fd, csrc = tempfile.mkstemp(suffix=".c", dir=out)
            os.close(fd)
            open(csrc, "w").write(count_c)
            cmd = ([cload.CC] + cload.CFLAGS + ["-I", str(c.parent), "-I", str(rdir), "-o", tmp, str(c), csrc]
                   + [str(p) for p in rt] + ["-lm"])
            r = subprocess.run(cmd, capture_output=True, text=True)
            os.unlink(csrc)
            if r.returncode != 0:
                os.unlink(tmp)
                raise cload.CompileError(r.stderr)
            os.replace(tmp, so)
        self.ffi = FFI()
        self.ffi.cdef(cload._cdef((rdir / "cc_phase.h").read_text()))
        self.ffi.cdef(cload._cdef(h.read_text()) + f"""
typedef struct {{ const {scene}_cc_ctx *inner; long *calls; }} {scene}_count_ctx;
int {scene}_count_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);""")
        self.lib = self.ffi.dlopen(str(so))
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
        st = lib.cc_plan(cfg, getattr(lib, f"{self.scene}_count_bounds"), cctx, s0, sd0, sg, sdg,
                         traj, cap, work, 2 * cap, res)
        self.calls = calls[0]
        arr = None
        if st == 0:
            arr = np.array([[traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd] for i in range(res.n_knots)])
        return st, res, arr
